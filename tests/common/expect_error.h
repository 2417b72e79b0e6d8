// The one ExpectError of the tests: calls fn and expects it to throw Error
// (InputError unless told) whose message contains every one of parts.
#pragma once

#include "util/error.h"

#include <gtest/gtest.h>

#include <initializer_list>
#include <string>

namespace plcr::test {

// context (e.g. the text parsed) is printed when nothing is thrown.
template <typename Error = InputError, typename Fn>
void ExpectError(Fn&& fn, std::initializer_list<std::string> parts, const std::string& context = "") {
  try {
    fn();
    ADD_FAILURE() << "no exception" << (context.empty() ? std::string() : " for:\n" + context);
  } catch (const Error& e) {
    const std::string what = e.what();
    for (const std::string& part : parts)
      EXPECT_NE(what.find(part), std::string::npos) << "message: " << what << "\nmissing: " << part;
  }
}

}  // namespace plcr::test
