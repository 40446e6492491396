#pragma once
// Programmer-error checks: abort with a message. Runtime failures use Status instead.

#include <cstdio>
#include <cstdlib>

#define SCROLLGRID_CHECK(cond, msg)                                                          \
  do {                                                                                       \
    if (!(cond)) {                                                                           \
      std::fprintf(stderr, "%s:%d: CHECK failed: %s: %s\n", __FILE__, __LINE__, #cond, msg); \
      std::abort();                                                                          \
    }                                                                                        \
  } while (0)

#ifdef NDEBUG
#define SCROLLGRID_DCHECK(cond, msg) \
  do {                               \
  } while (0)
#else
#define SCROLLGRID_DCHECK(cond, msg) SCROLLGRID_CHECK(cond, msg)
#endif
