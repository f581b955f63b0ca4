<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>pcl_dgr</name>
  <version>0.1.0</version>
  <description>
    Deep Global Registration (Choy, Dong, Koltun, CVPR 2020) for the Point Cloud Library:
    pcl::DGRRegistration, a drop-in replacement for SampleConsensusPrerejective that runs on a CPU
    with a shipped, trained 6D inlier network.
  </description>
  <maintainer email="pcl_dgr@example.org">pcl_dgr developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>cmake</buildtool_depend>
  <depend>libpcl-all-dev</depend>
  <depend>eigen</depend>
  <depend>flann</depend>
  <depend>boost</depend>
  <depend>libceres-dev</depend>
  <test_depend>catch2</test_depend>

  <export>
    <build_type>cmake</build_type>
  </export>
</package>
