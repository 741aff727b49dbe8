#include "imualign/formats/marker_table.h"

namespace imualign {

int MarkerTable::index_of(const std::string& label) const {
  for (std::size_t i = 0; i < labels.size(); ++i)
    if (labels[i] == label) return static_cast<int>(i);
  return -1;
}

}  // namespace imualign
