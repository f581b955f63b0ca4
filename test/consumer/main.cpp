// Registers two clouds with the installed library; exits 0 only if DGR converged.
#include <pcl_dgr/io/point_cloud_io.h>
#include <pcl_dgr/registration/dgr_registration.h>
#include <pcl_dgr/version.h>

#include <iostream>

int main(int argc, char** argv)
{
  if (argc != 3) {
    std::cerr << "usage: pcl_dgr_consumer SRC TGT\n";
    return 2;
  }
  try {
    auto src = pcl_dgr::io::loadPointCloud<pcl::PointXYZ>(argv[1]);
    auto tgt = pcl_dgr::io::loadPointCloud<pcl::PointXYZ>(argv[2]);
    pcl::DGRRegistration<pcl::PointXYZ> dgr(pcl_dgr::DGRParameters::forVoxelSize(0.004));
    dgr.setInputSource(src);
    dgr.setInputTarget(tgt);
    pcl::PointCloud<pcl::PointXYZ> aligned;
    dgr.align(aligned);
    std::cout << "pcl_dgr " << pcl_dgr::version() << ": converged " << dgr.hasConverged() << ", path "
              << pcl_dgr::core::toString(dgr.getPath()) << "\n"
              << dgr.getFinalTransformation() << "\n";
    return dgr.hasConverged() ? 0 : 1;
  } catch (const std::exception& e) {
    std::cerr << "pcl_dgr_consumer: " << e.what() << "\n";
    return 1;
  }
}
