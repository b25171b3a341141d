#include "core/analysis/paper_numbers.h"

#include <cmath>

#include "core/util/format.h"

namespace gran {

std::string paper_residence_text(double cycles) {
  if (!(cycles > 0.0) || !std::isfinite(cycles)) return significant(cycles);
  const double e = std::floor(std::log10(cycles));
  return significant(cycles / std::pow(10.0, e), 2) + "e" + std::to_string(static_cast<int>(e));
}

std::string paper_law_text(const VelocityLaw& law) {
  return "A " + shortest(law.A) + ", beta " + shortest(law.beta) + ", lambda " + shortest(law.lambda);
}

}  // namespace gran
