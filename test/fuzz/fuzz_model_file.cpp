// libFuzzer target for the sparse engine's model-file loader (pcl_dgr::sparse::ModelFile).
//
// Every input must either load or raise ModelFileError; anything else (crash, other exception,
// sanitizer report, huge allocation) is a finding. Built with FUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION,
// under which the loader does not reject a header checksum mismatch, so that mutations reach the
// metadata, table and architecture parsers. Inputs whose first byte is odd also verify the tensor
// checksums. A model that loads runs one forward on a 3-point tensor.
#include <pcl_dgr/sparse/model_file.h>

#include <cstdint>
#include <cstdlib>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
  using namespace pcl_dgr::sparse;
  LoadOptions options;
  options.verify_checksums = size > 0 && (data[0] & 1);
  try {
    const ModelFile mf = ModelFile::loadFromMemory(data, size, options);
    const ResUNet& net = *mf.network();
    const int D = net.config().dimension;
    std::vector<int32_t> coords(static_cast<size_t>(3 * D), 0);
    for (int d = 0; d < D; ++d) {
      coords[static_cast<size_t>(D + d)] = 1;
      coords[static_cast<size_t>(2 * D + d)] = d % 2 ? -3 : 2;
    }
    const SparseTensor x = SparseTensor::withOnes(D, coords, net.config().in_channels);
    const SparseTensor y = net.infer(x);
    if (y.size() != 3 || y.channels() != net.config().out_channels)
      std::abort();
  } catch (const ModelFileError&) {
  }
  return 0;
}
