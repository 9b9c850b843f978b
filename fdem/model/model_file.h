#pragma once
/// Reading a model file (TOML, keys in docs/model-file.md).

#include "model/model.h"

#include <filesystem>

namespace fdem::model
{

/// Read and check a model file and the mesh and materials it names.
/// Relative paths in the file are relative to the file's folder. Throws
/// InputError with a one-line message naming the file, key and value.
Model read_model(const std::filesystem::path& file);

} // namespace fdem::model
