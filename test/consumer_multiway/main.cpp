// Registers the fragments given on the command line with the installed multiway component and
// prints how many were placed; exits 0 only when every fragment was.
#include <pcl_dgr/io/point_cloud_io.h>
#include <pcl_dgr/multiway/dgr_multiway_registration.h>

#include <iostream>

int main(int argc, char** argv)
{
  pcl::registration::DGRMultiwayRegistration<pcl::PointXYZ> multiway;
  for (int k = 1; k < argc; ++k)
    multiway.addPointCloud(pcl_dgr::io::loadPointCloud<pcl::PointXYZ>(argv[k]));
  const bool ok = multiway.compute();
  std::cout << multiway.getResult().message << "\n";
  return ok ? 0 : 1;
}
