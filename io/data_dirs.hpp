// Where the binary finds the files it ships with (issue 18): the default config, the built
// dashboard and the assets. No source path is compiled in, so a moved install tree, or a .deb
// unpacked anywhere, still finds its own.
//
// In order, for each folder (the caller checks its flag, --config-dir or --web, first):
//  1. the environment variable (AUVTUNE_CONFIG_DIR, AUVTUNE_WEB_DIR, AUVTUNE_ASSETS_DIR), which
//     must then name a folder;
//  2. an install tree: <prefix>/share/auvtune/{config,web,assets} beside <prefix>/bin/auvtune,
//     the executable found from /proc/self/exe. When <prefix>/share/auvtune exists, nothing
//     else is looked at;
//  3. a build tree: the source folder named by auvtune_source_dir.txt, which CMake writes into
//     the build folder, found in the executable's folder or a folder above it (the test binaries
//     sit in build/tests/...). Config is <source>/config, the dashboard <source>/web/dist (or the
//     placeholder page until it is built), the assets <source>/assets.
#pragma once

#include <filesystem>

namespace auvtune::io {

enum class DataDir { kConfig, kWeb, kAssets };

// The folder; throws ConfigError (exit 2 in the CLI), naming the variable, when the variable
// names no folder, or when neither tree has it (the message says where it looked).
std::filesystem::path data_dir(DataDir which);

}  // namespace auvtune::io
