// cpp-httplib, for the console's sources. httplib.h includes <resolv.h>, whose macro `_res`
// (glibc's resolver state) renames a parameter of Eigen's headers, which PCL's include: the
// macro is dropped here, as nothing of the console uses the resolver's state.
#pragma once

#include <httplib.h>
#undef _res
