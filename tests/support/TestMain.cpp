// The main of the test programs: gtest's, with the sanitizer build's leak check run as the tests
// end rather than at exit (thead/base/LeakCheck.h).

#include <gtest/gtest.h>

#include "thead/base/LeakCheck.h"

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  const int status = RUN_ALL_TESTS();
  thead::core::checkLeaksNow();
  return status;
}
