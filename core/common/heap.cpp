#include "core/common/heap.h"

#include <malloc.h>

namespace wq {

void keep_freed_heap_memory() {
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
}

}  // namespace wq
