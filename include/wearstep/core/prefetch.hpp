#pragma once
// A read prefetch that the optimiser keeps (GCC 12 deletes a loop of __builtin_prefetch calls
// as having no effect). Prefetches change no result, only when the data arrives.

namespace wearstep {

inline void prefetch_line(const void* address) {
#if defined(__x86_64__) || defined(__i386__)
  asm volatile("prefetcht0 %0" : : "m"(*static_cast<const char*>(address)));
#else
  __builtin_prefetch(address);
#endif
}

}  // namespace wearstep
