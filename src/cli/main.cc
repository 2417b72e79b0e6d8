#include "cli/commands.h"

int main(int argc, char** argv) { return plcr::RunCli(argc, argv); }
