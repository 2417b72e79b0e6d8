// A test suite whose SetUpTestSuite fails must fail, not pass as skipped.
// GoogleTest then marks each of its tests "[  SKIPPED ]", and CTest's
// SKIP_REGULAR_EXPRESSION (set by gtest_discover_tests) counts a skip as a
// pass whatever the exit code: a broken fixture would hide every test of it.
// This listener ends the process with exit code 1 before the skip is printed.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>

namespace {

class SuiteSetUpCheck : public ::testing::EmptyTestEventListener {
  void OnTestStart(const ::testing::TestInfo& test) override {
    const ::testing::TestSuite* suite = ::testing::UnitTest::GetInstance()->current_test_suite();
    if (suite && suite->ad_hoc_test_result().Failed()) {
      std::fprintf(stderr, "[  FAILED  ] %s.%s: the suite's SetUpTestSuite failed (above)\n", test.test_suite_name(),
                   test.name());
      std::fflush(stdout);
      std::fflush(stderr);
      std::_Exit(1);
    }
  }
};

const bool kRegistered = [] {
  ::testing::UnitTest::GetInstance()->listeners().Append(new SuiteSetUpCheck);
  return true;
}();

}  // namespace
