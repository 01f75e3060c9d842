#include "volclip/core/Error.h"

#include <cstdio>
#include <cstdlib>

namespace volclip {

void checkFailed(const char* expression, const char* file, int line)
{
    std::fprintf(stderr, "volclip: internal error: CHECK(%s) failed at %s:%d\n", expression, file,
                 line);
    std::fflush(stderr);
    std::abort();
}

} // namespace volclip
