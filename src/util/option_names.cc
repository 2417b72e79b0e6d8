#include "util/option_names.h"

#include <map>
#include <mutex>

namespace plcr {

namespace {

struct Names {
  std::mutex mutex;
  std::map<std::string, std::string, std::less<>> by_field;
};
Names& Registry() {
  static Names* const names = new Names;  // never destroyed: messages may be made while the process exits
  return *names;
}

}  // namespace

std::string OptionName(std::string_view field) {
  Names& names = Registry();
  const std::lock_guard<std::mutex> lock(names.mutex);
  const auto it = names.by_field.find(field);
  return it != names.by_field.end() ? it->second : std::string(field);
}

void SetOptionName(std::string_view field, std::string_view name) {
  Names& names = Registry();
  const std::lock_guard<std::mutex> lock(names.mutex);
  names.by_field[std::string(field)] = std::string(name);
}

bool HasOptionName(std::string_view field) {
  Names& names = Registry();
  const std::lock_guard<std::mutex> lock(names.mutex);
  return names.by_field.count(field) > 0;
}

}  // namespace plcr
