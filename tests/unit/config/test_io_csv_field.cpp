// SPDX-License-Identifier: BSD-3-Clause
// formats/csv_field: the one function through which ddpd's CSV writers put text fields.

#include <catch2/catch.hpp>

#include "ddpd/formats/csv_field.hpp"

TEST_CASE("CsvField quotes only a field that needs it, doubling its quotes") {
  using ddpd::io::CsvField;
  CHECK(CsvField("") == "");
  CHECK(CsvField("out/sweep/delay_0.25") == "out/sweep/delay_0.25");
  CHECK(CsvField("converged") == "converged");
  CHECK(CsvField("a,b") == "\"a,b\"");
  CHECK(CsvField("say \"hi\"") == "\"say \"\"hi\"\"\"");
  CHECK(CsvField("a\nb") == "\"a\nb\"");
  CHECK(CsvField("a\rb") == "\"a\rb\"");
  CHECK(CsvField(" spaces stay ") == " spaces stay ");
}
