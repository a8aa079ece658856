// SHA-256 moved to core/sha256.h, so that the CSV loader in data/ can hash what it reads; this
// header stays for the code that includes it.
#pragma once

#include "handretarget/core/sha256.h"
