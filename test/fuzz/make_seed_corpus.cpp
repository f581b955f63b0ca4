// Writes a few tiny valid model files into a directory, as the seed corpus of fuzz_model_file.
//   fuzz_model_file_seeds <dir>
#include <pcl_dgr/sparse/model_file.h>

#include <cstdio>
#include <fstream>
#include <string>

int main(int argc, char** argv)
{
  using namespace pcl_dgr::sparse;
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s <output directory>\n", argv[0]);
    return 2;
  }
  int written = 0;
  for (int D : {1, 2, 3, 6}) {
    for (int variant = 0; variant < 2; ++variant) {
      ResUNetConfig c;
      c.name = "seed";
      c.dimension = D;
      c.in_channels = 1;
      c.out_channels = variant ? 2 : 1;
      c.conv1_kernel = D == 6 ? 1 : 3;
      c.encoder_channels = {1, 2};
      c.decoder_channels = {2, 1};
      c.block_kernels = {1, D == 6 ? 1 : 3};
      c.down_kernels = {D == 6 ? 1 : 3};
      c.normalize_output = variant == 1;
      ResUNet net(c);
      net.initialize(static_cast<uint64_t>(D * 10 + variant));
      ModelMetadata m;
      m.input_feature_type = "ones";
      m.voxel_size = 0.05 * (variant + 1);
      if (variant)
        m.training = {{"epochs", "1"}, {"seed", "x"}};
      const std::vector<uint8_t> bytes = ModelFile::serialize(net, m);
      // Odd first byte = checksums verified; the magic starts with 'P' (0x50, even): write both
      // interpretations by keeping the file as is (tensor checksums skipped).
      const std::string path = std::string(argv[1]) + "/seed_d" + std::to_string(D) + "_" + std::to_string(variant);
      std::ofstream f(path, std::ios::binary);
      f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
      written += f.good() ? 1 : 0;
    }
  }
  std::printf("wrote %d seeds to %s\n", written, argv[1]);
  return written == 8 ? 0 : 1;
}
