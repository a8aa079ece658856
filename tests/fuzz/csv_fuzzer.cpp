// libFuzzer target: the CSV loaders (data/csv.h parse_recording, serve/glove_inputs.h) on
// arbitrary bytes, in memory. What counts as a finding is in fuzz_inputs.h.
#include <cstddef>
#include <cstdint>

#include "fuzz_inputs.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  handretarget::fuzz::csv_input({reinterpret_cast<const char*>(data), size});
  return 0;
}
