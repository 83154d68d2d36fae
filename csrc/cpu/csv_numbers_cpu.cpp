// CPU kernel of torchlight::csv_numbers: the numbers of chosen columns of a plain CSV body (a calculation
// grid: x,y,z,nx,ny,nz,E,...), parsed in one pass (torchlight/intent/targets.py reads samples files with it).
//
// A building's 10 cm grid is a quarter of a million rows: numpy's loadtxt took a third of a second of the
// whole command, this pass takes a few hundredths. It reads only the plain form and says so otherwise:
// every row has the same number of cells, each a decimal number (digits, a sign, '.', an exponent),
// "nan" or empty (NaN); lines end with \n or \r\n; empty lines are skipped. Anything else (quotes, a
// leading '+', "inf", other text) returns ok = false, and the caller reads the file as before (and
// names a bad cell).
// std::from_chars rounds correctly, as numpy's reader does: the same doubles.
#include <torch/library.h>
#include <torch/torch.h>

#include <charconv>
#include <cmath>
#include <limits>
#include <vector>

namespace torchlight {

namespace {

inline bool blank(char c) { return c == ' ' || c == '\t'; }

// One cell [begin, end) as a double: false where it is not of the plain form.
inline bool cell_value(const char* begin, const char* end, double* out) {
  while (begin < end && blank(*begin)) ++begin;
  while (end > begin && blank(end[-1])) --end;
  if (begin == end) {
    *out = std::numeric_limits<double>::quiet_NaN();
    return true;
  }
  if (end - begin == 3 && (begin[0] | 0x20) == 'n' && (begin[1] | 0x20) == 'a' && (begin[2] | 0x20) == 'n') {
    *out = std::numeric_limits<double>::quiet_NaN();
    return true;
  }
  if (*begin == '+') return false;  // from_chars takes no leading '+' (numpy does: the careful reader's)
  for (const char* c = begin; c < end; ++c) {
    const char k = *c;
    if (!((k >= '0' && k <= '9') || k == '-' || k == '+' || k == '.' || k == 'e' || k == 'E')) return false;
  }
  const auto parsed = std::from_chars(begin, end, *out, std::chars_format::general);
  return parsed.ec == std::errc() && parsed.ptr == end;
}

}  // namespace

std::tuple<at::Tensor, at::Tensor> csv_numbers_cpu(const at::Tensor& text_in, at::IntArrayRef columns, int64_t width) {
  TORCH_CHECK(text_in.dim() == 1 && text_in.scalar_type() == at::kByte && text_in.device().is_cpu(),
              "csv_numbers: text must be a uint8 [N] CPU tensor");
  TORCH_CHECK(width >= 1, "csv_numbers: width must be >= 1");
  for (const int64_t c : columns) TORCH_CHECK(c >= 0 && c < width, "csv_numbers: column ", c, " outside 0..", width - 1);
  const at::Tensor text_c = text_in.contiguous();
  const char* text = reinterpret_cast<const char*>(text_c.data_ptr<uint8_t>());
  const int64_t size = text_c.size(0);
  const int64_t wanted = static_cast<int64_t>(columns.size());
  std::vector<int64_t> slot(width, -1);  // cell k of a row goes to output column slot[k]
  for (int64_t j = 0; j < wanted; ++j) slot[columns[j]] = j;

  std::vector<double> values;
  values.reserve(static_cast<size_t>(size / 8 + 16));
  std::vector<double> row(wanted);
  bool ok = true;
  int64_t rows = 0;
  for (int64_t at = 0; at < size && ok;) {
    int64_t line_end = at;
    while (line_end < size && text[line_end] != '\n') ++line_end;
    int64_t stop = line_end;
    if (stop > at && text[stop - 1] == '\r') --stop;
    if (stop > at) {  // an empty line is skipped
      int64_t cell = 0, start = at;
      for (int64_t i = at; i <= stop && ok; ++i) {
        if (i < stop && text[i] != ',') continue;
        if (cell >= width) {
          ok = false;
          break;
        }
        if (slot[cell] >= 0) {
          ok = cell_value(text + start, text + i, &row[slot[cell]]);
        } else {
          for (int64_t k = start; k < i && ok; ++k) ok = text[k] != '"';  // quoting: the careful reader's
        }
        ++cell;
        start = i + 1;
      }
      ok = ok && cell == width;
      if (ok) {
        values.insert(values.end(), row.begin(), row.end());
        ++rows;
      }
    }
    at = line_end + 1;
  }
  const at::Tensor said = at::full({}, ok, at::kBool);
  if (!ok) return {at::empty({0, wanted}, at::kDouble), said};
  at::Tensor out = at::empty({rows, wanted}, at::kDouble);
  std::copy(values.begin(), values.end(), out.data_ptr<double>());
  return {out, said};
}

TORCH_LIBRARY_IMPL(torchlight, CPU, m) { m.impl("csv_numbers", &csv_numbers_cpu); }

}  // namespace torchlight
