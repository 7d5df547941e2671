// The stream format: header rules, reader and writer, malformed input; the `key: value` lines
// its header shares with the other text formats (io::KeyValues).
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "rtw/error.hpp"
#include "rtw/io/keyvalues.hpp"
#include "rtw/stream/stream.hpp"
#include "test_util.hpp"

namespace rtw {
namespace {

using test::TempFile;

// Expects reading the header of `bytes` to throw a DataError whose message contains `what`.
void expect_bad(const std::string& bytes, const std::string& what) {
  TempFile f(bytes);
  Input in(f.path());
  try {
    StreamReader r(in);
    Frames block;
    while (r.read(block)) {
    }
    FAIL() << "no error for: " << bytes.substr(0, 80);
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos)
        << "message '" << e.what() << "' lacks '" << what << "'";
    EXPECT_EQ(e.source(), f.path());
  }
}

const std::string kGood = "RTW1\nchannels: 2\nformat: f64\ndomain: time\nrate: 20625\n";

TEST(Header, ParsesStandardKeysAndKeepsOthersInOrder) {
  Header h = Header::parse(
      "channels: 2\nformat: f32\ndomain: space\nrate: 500\nstart:  12.5  \nnames: a b\n"
      "units: m m/s^2\nhistory: one\nvehicle: shunter 2\nhistory: two");
  EXPECT_EQ(h.channels(), 2);
  EXPECT_EQ(h.format(), SampleFormat::f32);
  EXPECT_EQ(h.domain(), Domain::space);
  EXPECT_EQ(h.rate(), 500.0);
  EXPECT_EQ(h.start(), 12.5);
  EXPECT_EQ(h.names(), (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(h.units(), (std::vector<std::string>{"m", "m/s^2"}));
  EXPECT_EQ(h.history(), (std::vector<std::string>{"one", "two"}));
  EXPECT_EQ(h.get("vehicle"), "shunter 2");
  EXPECT_EQ(h.entries()[8].key, "vehicle");
  EXPECT_EQ(h.frame_bytes(), 8u);
}

TEST(Header, DefaultsForOptionalKeys) {
  Header h = Header::make(3, Domain::time, 100);
  EXPECT_EQ(h.start(), 0.0);
  EXPECT_EQ(h.names(), (std::vector<std::string>{"ch0", "ch1", "ch2"}));
  EXPECT_EQ(h.units(), (std::vector<std::string>{"-", "-", "-"}));
  EXPECT_EQ(h.channel_index("ch1"), 1);
  EXPECT_EQ(h.channel_index("2"), 2);
  EXPECT_THROW(h.channel_index("3"), DataError);
  EXPECT_THROW(h.channel_index("aba"), DataError);
}

TEST(Header, NameBeatsIndexWhenAChannelIsCalledByANumber) {
  Header h = Header::make(2, Domain::time, 1);
  h.set_channels({"1", "x"}, {"-", "-"});
  EXPECT_EQ(h.channel_index("1"), 0);
}

TEST(Header, SerializeParseRoundTrip) {
  Header h = Header::make(2, Domain::space, 500, SampleFormat::f32);
  h.set_start(-3.25);
  h.set_channels({"profile_left", "profile_right"}, {"m", "m"});
  h.add_history("rtw-x --a 'b c'");
  h.set("custom_key", "ünïcode value");
  std::string text = h.serialize();
  ASSERT_TRUE(text.starts_with("RTW1\n"));
  ASSERT_TRUE(text.ends_with("\n\n"));
  std::string body = text.substr(5, text.size() - 7);
  Header back = Header::parse(body);
  EXPECT_EQ(back.serialize(), text);
}

TEST(Header, AddAndRemoveChannelsKeepNamesAndUnitsConsistent) {
  Header h = Header::make(1, Domain::time, 10);
  h.add_channel("profile", "m");
  EXPECT_EQ(h.channels(), 2);
  EXPECT_EQ(h.names()[1], "profile");
  EXPECT_EQ(h.units()[1], "m");
  h.remove_channel(0);
  EXPECT_EQ(h.names(), std::vector<std::string>{"profile"});
  EXPECT_THROW(h.add_channel("profile", "m"), DataError);  // names are unique
}

TEST(StreamReader, BadHeadersEachGetAClearError) {
  expect_bad("", "empty input");
  expect_bad("RTW2\n\n", "not an RTW stream");
  expect_bad("PK\x03\x04 garbage", "not an RTW stream");
  expect_bad("RTW1\nchannels: 2\nformat: f64\ndomain: time\n\n", "missing required key 'rate'");
  expect_bad("RTW1\nchannels: 2\nformat: f64\ndomain: time\nrate: 1\nrate: 2\n\n",
             "'rate' repeated");
  expect_bad("RTW1\nchannels: 2\nformat: f64\ndomain: time\nrate: 0\n\n", "'rate' must be");
  expect_bad("RTW1\nchannels: 2\nformat: f64\ndomain: time\nrate: -5\n\n", "'rate' must be");
  expect_bad("RTW1\nchannels: 2\nformat: f64\ndomain: time\nrate: nan\n\n", "'rate' must be");
  expect_bad("RTW1\nchannels: 2\nformat: f64\ndomain: time\nrate: inf\n\n", "'rate' must be");
  expect_bad("RTW1\nchannels: 0\nformat: f64\ndomain: time\nrate: 1\n\n", "'channels' must be");
  expect_bad("RTW1\nchannels: 5000\nformat: f64\ndomain: time\nrate: 1\n\n", "'channels' must be");
  expect_bad("RTW1\nchannels: 2\nformat: f16\ndomain: time\nrate: 1\n\n", "'format' must be");
  expect_bad("RTW1\nchannels: 2\nformat: f64\ndomain: freq\nrate: 1\n\n", "'domain' must be");
  expect_bad(kGood + "names: a\n\n", "'names' has 1 names for 2 channels");
  expect_bad(kGood + "names: a a\n\n", "repeated");
  expect_bad(kGood + "units: m m m\n\n", "'units' has 3 units for 2 channels");
  expect_bad(kGood + "start: x\n\n", "'start' must be");
  expect_bad(kGood + "Bad_Key: 1\n\n", "bad key");
  expect_bad(kGood + "no colon\n\n", "expected 'key: value'");
  expect_bad(kGood + "note: \xff\xfe\n\n", "not UTF-8");
  expect_bad(kGood, "no ending empty line");
  expect_bad(kGood + "pad: " + std::string(70000, 'x') + "\n\n", "exceeds 64 KiB");
  std::string many;
  for (int i = 0; i < 3000; ++i) many += "k" + std::to_string(i) + ": 0123456789abcdefghij\n";
  expect_bad(kGood + many + "\n", "exceeds 64 KiB");
}

// The error KeyValues::parse throws for `text`, or "" if it accepts it.
std::string key_values_error(std::string_view text, const io::KeyValueRules& rules = {}) {
  try {
    io::KeyValues::parse(text, rules);
    return "";
  } catch (const DataError& e) {
    EXPECT_EQ(e.source(), "");  // the caller names the file
    return e.what();
  }
}

TEST(KeyValues, ReadsEntriesInOrderWithTheirLines) {
  const auto kv = io::KeyValues::parse("a: 1\nb: x: y\nc: \n", {});
  ASSERT_EQ(kv.entries().size(), 3u);
  EXPECT_EQ(kv.entries()[1].key, "b");
  EXPECT_EQ(kv.entries()[1].value, "x: y");  // split at the first separator only
  EXPECT_EQ(kv.entries()[1].line, 2);
  EXPECT_EQ(kv.entries()[2].value, "");
  EXPECT_EQ(kv.get("c"), "");
  EXPECT_EQ(kv.get("d"), std::nullopt);
}

TEST(KeyValues, RepeatedKeysAreRefusedNamingBothLinesUnlessAllowed) {
  io::KeyValueRules rules;
  rules.first_line = 2;
  EXPECT_EQ(key_values_error("a: 1\nb: 2\na: 3\n", rules),
            "line 4: key 'a' repeated (first on line 2)");
  rules.may_repeat = [](std::string_view k) { return k == "history"; };
  const auto kv = io::KeyValues::parse("history: x\na: 1\nhistory: y", rules);
  EXPECT_EQ(kv.all("history"), (std::vector<std::string>{"x", "y"}));
  EXPECT_EQ(kv.entries()[2].line, 4);
  rules.line_word = "header line";
  rules.key_word = "parameter";
  EXPECT_EQ(key_values_error("a: 1\na: 1", rules),
            "header line 3: parameter 'a' repeated (first on line 2)");
}

TEST(KeyValues, ALineWithoutAKeyIsRefusedQuotingIt) {
  EXPECT_EQ(key_values_error("a: 1\nno separator\n"),
            "line 2: expected 'key: value', got 'no separator'");
  EXPECT_EQ(key_values_error(": 1"), "line 1: expected 'key: value', got ': 1'");
  EXPECT_EQ(key_values_error("a:1"), "line 1: expected 'key: value', got 'a:1'");  // ": " needed
  EXPECT_EQ(key_values_error("a: 1\n\n"), "line 2: expected 'key: value', got ''");
  // A long line is cut in the message.
  EXPECT_EQ(key_values_error(std::string(200, 'x')),
            "line 1: expected 'key: value', got '" + std::string(80, 'x') + "...'");
}

TEST(KeyValues, SpaceAndCommentsAsEachFormatSays) {
  io::KeyValueRules header;
  header.separator = ":";
  header.space = " \t";
  const auto h = io::KeyValues::parse("rate:\t 2 \nk : v", header);
  EXPECT_EQ(h.get("rate"), "2");
  EXPECT_EQ(h.entries()[1].key, "k ");  // the key is not trimmed: the stream refuses it
  EXPECT_EQ(io::KeyValues::parse("a:  1 ", {}).get("a"), " 1 ");  // verbatim by default

  io::KeyValueRules params = header;
  params.space = " \t\r";
  params.hand_written = true;
  const auto p = io::KeyValues::parse("# note\n\n  k_s : 3  # N/m\r\n\t\nc:4\n", params);
  ASSERT_EQ(p.entries().size(), 2u);
  EXPECT_EQ(p.entries()[0].key, "k_s");
  EXPECT_EQ(p.entries()[0].value, "3");
  EXPECT_EQ(p.entries()[0].line, 3);
  EXPECT_EQ(p.entries()[1].line, 5);
  EXPECT_EQ(key_values_error("# a\nm_s 3 # kg", params),
            "line 2: expected 'key: value', got 'm_s 3'");
}

TEST(KeyValues, PrintsOneLinePerEntry) {
  io::KeyValues kv;
  kv.add("a", "1");
  kv.add("b", "two\nlines");
  EXPECT_EQ(kv.print(), "a: 1\nb: two lines\n");
  EXPECT_EQ(io::KeyValues::parse(kv.print()).get("b"), "two lines");
}

TEST(StreamReader, TruncatedLastFrameSaysHowManyBytesWereLeft) {
  std::string bytes = kGood + "\n" + std::string(16 * 3 + 5, '\0');
  expect_bad(bytes, "truncated last frame: 5 bytes left over (a frame is 16 bytes)");
}

TEST(StreamReader, NonFiniteSamplesAreRefusedByDefaultNamingChannelAndIndex) {
  Header h = Header::make(2, Domain::time, 10);
  h.set_channels({"aba_left", "aba_right"}, {"m/s^2", "m/s^2"});
  Frames f = Frames::Zero(100000, 2);
  f(70001, 1) = std::numeric_limits<double>::quiet_NaN();
  TempFile file;
  test::write_stream(file.path(), h, f);
  expect_bad(file.contents(), "channel aba_right sample 70001 is NaN");
  Input in(file.path());
  StreamReader r(in, {.allow_nonfinite = true});
  Frames all = r.read_all();
  EXPECT_TRUE(std::isnan(all(70001, 1)));
}

TEST(StreamReader, InfIsNamedToo) {
  Header h = Header::make(1, Domain::time, 10, SampleFormat::f32);
  Frames f = Frames::Zero(3, 1);
  f(2, 0) = -std::numeric_limits<double>::infinity();
  TempFile file;
  test::write_stream(file.path(), h, f);
  expect_bad(file.contents(), "channel ch0 sample 2 is infinite");
}

TEST(Stream, F64RoundTripIsBitExactBlockByBlock) {
  Header h = Header::make(3, Domain::time, 20625);
  Frames f = test::random_frames(200003, 3);
  f(5, 0) = std::numeric_limits<double>::denorm_min();
  f(6, 1) = -0.0;
  TempFile file;
  {
    Output out(file.path());
    StreamWriter w(out, h);
    for (Eigen::Index i = 0; i < f.rows(); i += 70001)
      w.write(f.middleRows(i, std::min<Eigen::Index>(70001, f.rows() - i)));
    out.commit();
  }
  EXPECT_EQ(file.contents().size(), h.serialize().size() + 200003u * 24u);
  Input in(file.path());
  StreamReader r(in);
  Frames block, back(0, 3);
  while (Eigen::Index n = r.read(block, 999)) {
    ASSERT_LE(n, 999);
    back.conservativeResize(back.rows() + n, 3);
    back.bottomRows(n) = block;
  }
  ASSERT_EQ(back.rows(), f.rows());
  EXPECT_EQ(std::memcmp(back.data(), f.data(), sizeof(double) * f.size()), 0);
  EXPECT_TRUE(std::signbit(back(6, 1)));
}

TEST(Stream, F32StoresTheNearestFloat) {
  Header h = Header::make(1, Domain::time, 1, SampleFormat::f32);
  Frames f(3, 1);
  f << 0.1, 1e-3, -7.5;
  TempFile file;
  test::write_stream(file.path(), h, f);
  EXPECT_EQ(file.contents().size(), h.serialize().size() + 12u);
  Frames back = read_signal(file.path()).frames;
  for (int i = 0; i < 3; ++i)
    EXPECT_EQ(back(i, 0), static_cast<double>(static_cast<float>(f(i, 0))));
}

TEST(Stream, LittleEndianBytesOnDisk) {
  Header h = Header::make(1, Domain::time, 1);
  Frames f(1, 1);
  f << 1.0;  // 0x3FF0000000000000
  TempFile file;
  test::write_stream(file.path(), h, f);
  std::string bytes = file.contents().substr(h.serialize().size());
  ASSERT_EQ(bytes.size(), 8u);
  EXPECT_EQ(static_cast<unsigned char>(bytes[7]), 0x3F);
  EXPECT_EQ(static_cast<unsigned char>(bytes[6]), 0xF0);
  EXPECT_EQ(bytes[0], 0);
}

TEST(Output, UncommittedFileLeavesNothingBehind) {
  TempFile dir_marker;
  std::string target = dir_marker.path() + ".out";
  {
    Output out(target);
    out.write("partial");
  }
  EXPECT_FALSE(std::filesystem::exists(target));
  for (const auto& e :
       std::filesystem::directory_iterator(std::filesystem::path(target).parent_path()))
    EXPECT_FALSE(e.path().string().starts_with(target)) << e.path();
}

TEST(Output, CommitRenamesIntoPlace) {
  TempFile marker;
  std::string target = marker.path() + ".out";
  {
    Output out(target);
    out.write("complete");
    out.commit();
  }
  std::ifstream in(target);
  std::string s;
  in >> s;
  EXPECT_EQ(s, "complete");
  std::filesystem::remove(target);
}

TEST(Output, ADeviceIsWrittenInPlaceNotReplaced) {
  {
    Output out("/dev/null");
    out.write("discarded");
    out.commit();
  }
  struct stat st {};
  ASSERT_EQ(::stat("/dev/null", &st), 0);
  EXPECT_TRUE(S_ISCHR(st.st_mode)) << "/dev/null was replaced by a regular file";
  EXPECT_THROW(Output("/tmp"), DataError);  // a directory
}

TEST(Output, UnwritableDirectoryIsADataError) {
  EXPECT_THROW(Output("/nonexistent-dir/x.rtw"), DataError);
}

TEST(Numbers, FormatIsShortestRoundTrip) {
  std::mt19937_64 rng(7);
  for (int i = 0; i < 10000; ++i) {
    std::uint64_t bits = rng();
    double v;
    std::memcpy(&v, &bits, 8);
    if (!std::isfinite(v)) continue;
    auto back = parse_number(format_number(v));
    ASSERT_TRUE(back);
    ASSERT_EQ(std::memcmp(&*back, &v, 8), 0) << format_number(v);
  }
  EXPECT_EQ(format_number(0.1), "0.1");
  EXPECT_EQ(format_number(500), "500");
  EXPECT_FALSE(parse_number("1.5x"));
  EXPECT_FALSE(parse_number(""));
  EXPECT_FALSE(parse_number("1,5"));
  EXPECT_EQ(parse_number("+2.5"), 2.5);
}

}  // namespace
}  // namespace rtw
