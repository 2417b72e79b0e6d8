// Exit codes of the plcr executable (README "Exit codes"). CLI11 uses 100-127
// for its own parse errors.
#pragma once

namespace plcr {

enum ExitCode : int {
  kExitOk = 0,
  kExitFailure = 1,      // an unexpected error
  kExitBadInput = 2,     // an input file is missing, unreadable or malformed
  kExitBadOption = 3,    // an option value is invalid
  kExitOutputError = 4,  // an output could not be written
  kExitInterrupted = 5,  // stopped by SIGINT/SIGTERM (outputs closed cleanly)
  kExitClipsFailed = 6,  // plcr batch: some clips failed (batch_summary lists them)
};

}  // namespace plcr
