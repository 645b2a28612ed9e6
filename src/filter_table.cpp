#include "filter_table.h"

#include "errors.h"

namespace pbrtfilm {

FilterTable FilterTable::Make(const FilterParams& f, int size) {
  ValidateFilterParams(f);
  if (size < 0 || size > 65536) throw UsageError("filter table size must be 1..65536 or exact");
  FilterTable t;
  t.filter = f;
  t.size = size;
  t.invRadius = {1 / f.radius.x, 1 / f.radius.y};
  if (size > 0) {
    t.tx.resize(size_t(size));
    t.ty.resize(size_t(size));
    for (int i = 0; i < size; ++i) {
      // pbrt-v3: (x + 0.5f) * filter->radius.x / filterTableWidth, multiply first.
      t.tx[size_t(i)] = Evaluate1D(f, 0, (float(i) + 0.5f) * f.radius.x / float(size));
      t.ty[size_t(i)] = Evaluate1D(f, 1, (float(i) + 0.5f) * f.radius.y / float(size));
    }
  }
  return t;
}

}  // namespace pbrtfilm
