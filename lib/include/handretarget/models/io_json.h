// JSON form of ModelIo, shared by the architectures' architecture() records.
#pragma once

#include "handretarget/core/json_reader.h"
#include "handretarget/models/model.h"

namespace handretarget {

nlohmann::json model_io_to_json(const ModelIo& io);
ModelIo model_io_from_json(const nlohmann::json& j, const std::string& path);

}  // namespace handretarget
