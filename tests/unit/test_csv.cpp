// CSV import and export: layouts, quoting, the bit-exact round trip.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "rtw/convert/convert.hpp"
#include "rtw/convert/csv.hpp"
#include "rtw/error.hpp"
#include "test_util.hpp"

namespace rtw {
namespace {

using test::error_of;
using test::TempFile;

Signal import(const std::string& csv, CsvImportOptions o) {
  TempFile in_file(csv), out_file;
  Input in(in_file.path());
  Output out(out_file.path());
  csv_to_stream(in, out, o);
  out.commit();
  return read_signal(out_file.path(), {.allow_nonfinite = true});
}

TEST(Csv, SkipsCommentsBlankLinesAndCarriageReturns) {
  TempFile f("# exported\r\n a , b \r\n\r\n1,2\r\n# mid\r\n3,-4e-3\r\n");
  Input in(f.path());
  CsvReader csv(in);
  EXPECT_EQ(csv.columns(), (std::vector<std::string>{"a", "b"}));
  std::vector<double> row;
  ASSERT_TRUE(csv.next(row));
  EXPECT_EQ(row, (std::vector<double>{1, 2}));
  ASSERT_TRUE(csv.next(row));
  EXPECT_EQ(csv.line(), 6u);
  EXPECT_EQ(row, (std::vector<double>{3, -4e-3}));
  EXPECT_FALSE(csv.next(row));
}

TEST(Csv, RaggedAndNonNumericRowsNameTheLine) {
  TempFile ragged("a,b\n1,2\n3\n");
  Input in(ragged.path());
  CsvReader csv(in);
  std::vector<double> row;
  csv.next(row);
  EXPECT_EQ(error_of([&] { csv.next(row); }), "line 3: 1 fields, expected 2");
  TempFile text("a,b\n1,2\n\n3,abc\n");
  Input in2(text.path());
  CsvReader csv2(in2);
  csv2.next(row);
  EXPECT_EQ(error_of([&] { csv2.next(row); }), "line 4, column b: 'abc' is not a number");
}

TEST(Csv, EmptyInputHasNoHeaderRow) {
  TempFile f("");
  Input in(f.path());
  EXPECT_NE(error_of([&] { CsvReader csv(in); }).find("empty input"), std::string::npos);
}

TEST(CsvImport, RoundTripIsBitExactForF64) {
  Frames f = test::random_frames(5000, 3, 11);
  f(0, 0) = 1e-310;  // subnormal
  f(1, 1) = -0.0;
  f(2, 2) = std::nan("");
  std::string csv = "x,y,z\n";
  for (Eigen::Index i = 0; i < f.rows(); ++i)
    csv += csv_line(std::span<const double>(f.row(i).data(), 3));
  Signal s = import(csv, {.rate = 20625});
  ASSERT_EQ(s.frames.rows(), f.rows());
  EXPECT_EQ(std::memcmp(s.frames.data(), f.data(), 8 * f.size()), 0);
  EXPECT_EQ(s.header.names(), (std::vector<std::string>{"x", "y", "z"}));
  EXPECT_EQ(s.header.rate(), 20625);

  TempFile stream_file, back_file;
  test::write_stream(stream_file.path(), s.header, s.frames);
  {
    Input in(stream_file.path());
    StreamReader r(in, {.allow_nonfinite = true});
    Output out(back_file.path());
    stream_to_csv(r, out);
    out.commit();
  }
  EXPECT_EQ(back_file.contents(), csv);
}

TEST(CsvImport, AxisColumnGivesStartAndRateScaleAndRenameFixUnits) {
  Signal s = import("dist_on_track,Height_left\n100.000,1.5\n100.002,-2\n100.004,0.25\n",
                    {.domain = Domain::space,
                     .units = {"m"},
                     .axis = "dist_on_track",
                     .scale = {{"Height_left", 1e-3}},
                     .rename = {{"Height_left", "profile_left"}},
                     .history = "rtw-convert test"});
  EXPECT_EQ(s.header.rate(), 500.0);
  EXPECT_DOUBLE_EQ(s.header.start(), 100.0);
  EXPECT_EQ(s.header.domain(), Domain::space);
  EXPECT_EQ(s.header.names(), std::vector<std::string>{"profile_left"});
  EXPECT_EQ(s.header.units(), std::vector<std::string>{"m"});
  EXPECT_EQ(s.header.history(), std::vector<std::string>{"rtw-convert test"});
  ASSERT_EQ(s.frames.rows(), 3);
  EXPECT_DOUBLE_EQ(s.frames(0, 0), 1.5e-3);
  EXPECT_DOUBLE_EQ(s.frames(1, 0), -2e-3);
}

TEST(CsvImport, AxisSpacingDeviationNamesTheFirstBadRow) {
  std::string csv = "t,a\n0,1\n0.1,1\n# note\n0.2,1\n0.35,1\n0.4,1\n";
  std::string e = error_of([&] { import(csv, {.axis = "t"}); });
  EXPECT_NE(e.find("line 6: axis t = 0.35 deviates from uniform spacing"), std::string::npos) << e;
  e = error_of([&] { import("t,a\n1,1\n0,1\n", {.axis = "t"}); });
  EXPECT_NE(e.find("does not increase"), std::string::npos) << e;
  e = error_of([&] { import("t,a\n1,1\n", {.axis = "nope"}); });
  EXPECT_NE(e.find("--axis: no column 'nope'"), std::string::npos) << e;
}

TEST(CsvImport, ColumnNamesMustBeChannelNames) {
  std::string e = error_of([&] { import("Height left,b\n1,2\n", {.rate = 1}); });
  EXPECT_NE(e.find("bad channel name 'Height left'"), std::string::npos) << e;
  Signal s = import("Height left,b\n1,2\n", {.rate = 1, .rename = {{"Height left", "h"}}});
  EXPECT_EQ(s.header.names()[0], "h");
}

TEST(RawImport, SamplesReadAsTheLayoutSays) {
  float values[4] = {1.5f, -2.0f, 3.25f, 0.0f};
  TempFile raw(std::string(reinterpret_cast<const char*>(values), sizeof values)), out_file;
  Header layout = Header::make(2, Domain::time, 2667, SampleFormat::f32);
  {
    Input in(raw.path());
    Output out(out_file.path());
    raw_to_stream(in, out, layout);
    out.commit();
  }
  Signal s = read_signal(out_file.path());
  ASSERT_EQ(s.frames.rows(), 2);
  EXPECT_EQ(s.frames(1, 0), 3.25);
  TempFile back;
  {
    Input in(out_file.path());
    StreamReader r(in);
    Output out(back.path());
    stream_to_raw(r, out, std::nullopt);
    out.commit();
  }
  EXPECT_EQ(back.contents(), raw.contents());
}

}  // namespace
}  // namespace rtw
