// disc::io::open_dataset: Replica, ScanNet, TUM RGB-D and 7-Scenes sequences behind one
// interface (disc::io::dataset). Link libstb.
#pragma once

#include <disc/io/datasets/common.hpp>
#include <disc/io/datasets/replica.hpp>
#include <disc/io/datasets/scannet.hpp>
#include <disc/io/datasets/sevenscenes.hpp>
#include <disc/io/datasets/tum.hpp>

#include <filesystem>
#include <string_view>

namespace disc::io {

/// Opens `root` as a sequence of `format` (see open_replica, open_scannet, open_tum,
/// open_7scenes for each layout and its defaults).
inline dataset open_dataset(const std::filesystem::path& root, dataset_format format,
                            const dataset_options& options = {}) {
  switch (format) {
    case dataset_format::replica:
      return open_replica(root, options);
    case dataset_format::scannet:
      return open_scannet(root, options);
    case dataset_format::tum:
      return open_tum(root, options);
    case dataset_format::seven_scenes:
      return open_7scenes(root, options);
  }
  throw error("disc::io::open_dataset", "unknown dataset format");
}

/// open_dataset with the format's name ("replica", "scannet", "tum", "7scenes"), for CLIs.
inline dataset open_dataset(const std::filesystem::path& root, std::string_view format,
                            const dataset_options& options = {}) {
  return open_dataset(root, parse_dataset_format(format), options);
}

}  // namespace disc::io
