#pragma once
/// @file The PCL point type of an FCGF descriptor (32 floats), registered so that PCL's k-d trees,
/// correspondence estimation and pcl::DGRRegistration see all 32 dimensions.

#include <pcl/point_representation.h>
#include <pcl/register_point_struct.h>

#include <ostream>

namespace pcl {

/// @brief One FCGF descriptor: 32 floats, unit length (NaN where a point has none).
struct FCGFSignature32 {
  float histogram[32] = {0.f};
  static constexpr int descriptorSize() { return 32; }

  friend std::ostream& operator<<(std::ostream& os, const FCGFSignature32& p)
  {
    os << "(";
    for (int i = 0; i < 32; ++i)
      os << (i ? ", " : "") << p.histogram[i];
    return os << ")";
  }
};

} // namespace pcl

POINT_CLOUD_REGISTER_POINT_STRUCT(pcl::FCGFSignature32, (float[32], histogram, fcgf))

namespace pcl {
// Without this specialisation PCL's DefaultPointRepresentation keeps 3 of the 32 dimensions.
template <>
class DefaultPointRepresentation<FCGFSignature32> : public DefaultFeatureRepresentation<FCGFSignature32> {};
} // namespace pcl
