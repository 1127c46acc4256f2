// Paths fixed when the build was configured, each overridable from the environment.
#pragma once

#include <string>

namespace orthonet::testing {

// The shared/ folder (models, datasets, golden vectors): $ORTHONET_SHARED_DIR, else the folder
// beside the checkout that configured this build.
std::string SharedDir();

// The orthonetd that daemon suites start: $ORTHONET_TEST_ORTHONETD (tests/run.sh points it at
// the ThreadSanitizer tree's daemon, so that the suites need not be rebuilt there), else this
// build tree's.
std::string OrthonetdPath();

}  // namespace orthonet::testing
