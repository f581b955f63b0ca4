#pragma once
/// @file Symbol visibility of the pcl_dgr libraries.
///
/// The libraries are compiled with -fvisibility=hidden: only what the public headers declare is
/// exported. Every public header brackets its declarations with PCL_DGR_API_BEGIN / PCL_DGR_API_END,
/// so helpers private to a source file (anonymous namespaces, src/ headers) stay internal. PCL's own
/// PCL_EXPORTS is empty on Linux, so pcl_dgr cannot reuse it.

///
/// Explicit template instantiations also need PCL_DGR_INSTANTIATION: PCL's point types are compiled
/// hidden inside pcl_dgr's translation units, and GCC gives an instantiation the narrowest visibility
/// of its template arguments unless the instantiation itself names one.

#if defined(_WIN32)
#define PCL_DGR_API_BEGIN
#define PCL_DGR_API_END
#define PCL_DGR_INSTANTIATION
#else
#define PCL_DGR_API_BEGIN _Pragma("GCC visibility push(default)")
#define PCL_DGR_API_END _Pragma("GCC visibility pop")
#define PCL_DGR_INSTANTIATION __attribute__((visibility("default")))
#endif
