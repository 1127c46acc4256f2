// The area under the ROC curve of a score that should be higher for positives (new objects) than
// for negatives (known ones): the Mann-Whitney statistic, ties counted half. -1 when a side is
// empty.
#pragma once

#include <vector>

namespace orthonet {

double Auroc(const std::vector<double>& positives, const std::vector<double>& negatives);

}  // namespace orthonet
