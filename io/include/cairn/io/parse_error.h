// io::ParseError is core::ParseError (cairn/core/parse_error.h): the error of every reader and
// of configuration loading, "<file>:<line>: <what>".
#pragma once

#include "cairn/core/parse_error.h"

namespace cairn::io {

using core::ParseError;

}  // namespace cairn::io
