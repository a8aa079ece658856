// libFuzzer target: the protocol v2 hello parser and the server-hello decoder (serve/hello.h) on
// arbitrary bytes. What counts as a finding is in fuzz_inputs.h.
#include <cstddef>
#include <cstdint>

#include "fuzz_inputs.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  handretarget::fuzz::hello_input({reinterpret_cast<const std::byte*>(data), size});
  return 0;
}
