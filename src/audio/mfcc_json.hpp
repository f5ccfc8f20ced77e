// MfccConfig as JSON (model files, the feature cache): kept out of the public mfcc.hpp so
// users of the library need no JSON headers.
#pragma once
#include <nlohmann/json_fwd.hpp>

#include "transgesture/mfcc.hpp"

namespace transgesture {

// One key per field; from_json fills missing keys with defaults, rejects unknown keys and
// wrong types with an Error naming the key, then calls Validate().
void to_json(nlohmann::json& j, const MfccConfig& c);
void from_json(const nlohmann::json& j, MfccConfig& c);

}  // namespace transgesture
