// UTF-8 validity, as protobuf checks it on every `string` field: a message with an invalid one
// fails to serialize on the sender and to parse on the receiver, so a client checks its strings
// first and says which one is wrong.
#pragma once

#include <string_view>

namespace geodesic {

// Well-formed UTF-8: no overlong forms, no surrogates, nothing above U+10FFFF.
bool IsValidUtf8(std::string_view text);

}  // namespace geodesic
