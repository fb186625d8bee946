// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// A text field of a CSV that ddpd writes (sweep.csv's directory, a status name), as RFC 4180
// has it: a field holding ',', '"', CR or LF is put in double quotes, each '"' in it doubled,
// so that a directory named "a,b" or one with a newline stays one field. Any other field is
// written as it is, so the CSVs of ordinary runs keep their bytes. Numbers are written by
// AppendNumber (number_format.hpp) and never need quoting.

#include <string>
#include <string_view>

namespace ddpd::io {

std::string CsvField(std::string_view text);

}  // namespace ddpd::io
