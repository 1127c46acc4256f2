// orthonetd's configuration table (config_table.cpp): one typed key per setting, of the kinds in
// orthonet/core/settings/setting_keys.h, which knows how to set its field from text, print it,
// and what --help and docs/configuration.md say of it.
#pragma once

#include <vector>

#include "app/server_config.h"
#include "orthonet/core/settings/setting_keys.h"

namespace orthonet::config {

// The kinds of key (orthonet/core/settings/setting_keys.h), over ServerConfig.
using K = settings::KeysOf<ServerConfig>;
using Option = K::Key;
using settings::NumberBetween;
using settings::OrSay;
using settings::ParseNumber;
using settings::Str;

// Every key, in the order --help lists them.
const std::vector<Option>& Options();

}  // namespace orthonet::config
