// SHA-256 (FIPS 180-4), used to record which data files a model was trained on, so that
// `sha256sum file.csv` can be compared with the model file's metadata. In core so that a
// loader hashes the very bytes it parsed (data/csv.h's Recording::source_sha256).
#pragma once

#include <string>
#include <string_view>

namespace handretarget {

// Lower-case hex digest of bytes.
std::string sha256_hex(std::string_view bytes);

}  // namespace handretarget
