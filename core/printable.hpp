#pragma once
// Text from input files ends up in messages: control characters (C0, DEL, and UTF-8-encoded C1
// such as CSI) are written as \xNN so that a crafted file cannot drive the user's terminal.
#include <string>
#include <string_view>

namespace umbra {

std::string printable(std::string_view text);

}  // namespace umbra
