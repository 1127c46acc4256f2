// The encoder's setting keys (GOOD's good_*, the CNN's cnn_*), typed once: orthonetd's
// configuration and orthonet-eval's flags (--cnn-input for cnn_input) parse and document them
// from this table. Where the CNN's model is found (cnn_model) is each program's own.
#pragma once

#include <vector>

#include "orthonet/core/encoders/encoder_factory.h"
#include "orthonet/core/settings/setting_keys.h"

namespace orthonet {

using EncoderKey = settings::KeysOf<EncoderSettings>::Key;

// In the order --help lists them.
const std::vector<EncoderKey>& EncoderKeys();

}  // namespace orthonet
