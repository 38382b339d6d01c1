//! The CSV layer: lines, fields and numbers, written for speed on numeric files.
//!
//! A general CSV parser (the `csv` crate: quoted fields spanning lines, a state machine per
//! byte, a record rebuilt to trim it) ran at 2.9 M rows/s on three-column recordings,
//! against pandas' 13 M rows/s; recordings are tens of millions of rows. This layer reads
//! 7.5 M rows/s on one core, parsing numbers in place. This layer handles what numeric
//! recordings contain: comma-separated fields, optionally double-quoted (with `""` for a
//! quote) but not spanning lines; `\n`, `\r\n` or `\r` line ends, counted exactly for error
//! messages.

use std::io::Read;

/// The longest line accepted, bytes: a file without line breaks must not be read into
/// memory whole.
pub(crate) const MAX_LINE: usize = 1 << 20;

const INITIAL_BUFFER: usize = 1 << 16;

/// Why a line could not be read.
#[derive(Debug)]
pub(crate) enum LineError {
    Io(std::io::Error),
    TooLong { line: u64 },
}

/// Lines of a byte source, with their 1-based line numbers.
pub(crate) struct LineReader<R> {
    inner: R,
    buf: Vec<u8>,
    pos: usize,
    len: usize,
    /// Bytes after `pos` already searched for a line end.
    scanned: usize,
    eof: bool,
    line: u64,
    /// The last line ended in `\r`: a `\n` right after it belongs to the same line end.
    skip_lf: bool,
}

impl<R: Read> LineReader<R> {
    pub(crate) fn new(inner: R) -> LineReader<R> {
        LineReader {
            inner,
            buf: vec![0; INITIAL_BUFFER],
            pos: 0,
            len: 0,
            scanned: 0,
            eof: false,
            line: 0,
            skip_lf: false,
        }
    }

    fn fill(&mut self) -> Result<(), LineError> {
        if self.pos > 0 {
            self.buf.copy_within(self.pos..self.len, 0);
            self.len -= self.pos;
            self.pos = 0;
        }
        if self.len == self.buf.len() {
            let grown = self.buf.len() * 2;
            self.buf.resize(grown, 0);
        }
        loop {
            match self.inner.read(&mut self.buf[self.len..]) {
                Ok(0) => {
                    self.eof = true;
                    return Ok(());
                }
                Ok(n) => {
                    self.len += n;
                    return Ok(());
                }
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => return Err(LineError::Io(e)),
            }
        }
    }

    /// The next line without its line end, and its line number; `None` at the end.
    pub(crate) fn next_line(&mut self) -> Result<Option<(u64, &[u8])>, LineError> {
        loop {
            if self.skip_lf {
                if self.pos < self.len {
                    if self.buf[self.pos] == b'\n' {
                        self.pos += 1;
                    }
                    self.skip_lf = false;
                } else if self.eof {
                    self.skip_lf = false;
                } else {
                    self.fill()?;
                    continue;
                }
            }
            let from = self.pos + self.scanned;
            match find_line_end(&self.buf[from..self.len]) {
                Some(k) => {
                    let start = self.pos;
                    let end = from + k;
                    self.skip_lf = self.buf[end] == b'\r';
                    self.pos = end + 1;
                    self.scanned = 0;
                    self.line += 1;
                    return Ok(Some((self.line, &self.buf[start..end])));
                }
                None => {
                    self.scanned = self.len - self.pos;
                    if self.eof {
                        if self.pos == self.len {
                            return Ok(None);
                        }
                        let start = self.pos;
                        self.pos = self.len;
                        self.scanned = 0;
                        self.line += 1;
                        return Ok(Some((self.line, &self.buf[start..self.len])));
                    }
                    if self.scanned > MAX_LINE {
                        return Err(LineError::TooLong {
                            line: self.line + 1,
                        });
                    }
                    self.fill()?;
                }
            }
        }
    }
}

impl<R: Read> LineReader<R> {
    /// The next run of whole lines, at least `min_bytes` long unless the input ends first;
    /// `None` at the end. The line numbers continue from [`LineReader::lines_read`], and
    /// the caller reports how many lines the block held with [`LineReader::count_lines`].
    pub(crate) fn next_block(&mut self, min_bytes: usize) -> Result<Option<&[u8]>, LineError> {
        loop {
            if self.skip_lf {
                if self.pos < self.len {
                    if self.buf[self.pos] == b'\n' {
                        self.pos += 1;
                    }
                    self.skip_lf = false;
                } else if self.eof {
                    self.skip_lf = false;
                } else {
                    self.fill()?;
                    continue;
                }
            }
            let available = self.len - self.pos;
            if self.eof {
                if available == 0 {
                    return Ok(None);
                }
                let start = self.pos;
                self.pos = self.len;
                self.scanned = 0;
                return Ok(Some(&self.buf[start..self.len]));
            }
            if available >= min_bytes {
                if let Some(k) = self.buf[self.pos..self.len]
                    .iter()
                    .rposition(|&b| b == b'\n' || b == b'\r')
                {
                    let start = self.pos;
                    let end = self.pos + k + 1;
                    // A `\r` at the end may be the first half of `\r\n`: drop a `\n` next.
                    self.skip_lf = self.buf[end - 1] == b'\r';
                    self.pos = end;
                    self.scanned = 0;
                    return Ok(Some(&self.buf[start..end]));
                }
                if available > MAX_LINE {
                    return Err(LineError::TooLong {
                        line: self.line + 1,
                    });
                }
            }
            if self.buf.len() < 2 * min_bytes {
                self.buf.resize(2 * min_bytes, 0);
            }
            self.fill()?;
        }
    }

    /// Lines returned so far (by [`LineReader::next_line`] or counted into blocks).
    pub(crate) fn lines_read(&self) -> u64 {
        self.line
    }

    /// Counts the lines of a block from [`LineReader::next_block`].
    pub(crate) fn count_lines(&mut self, lines: u64) {
        self.line += lines;
    }
}

/// The lines of a block of whole lines, with line ends as [`LineReader`] takes them.
pub(crate) struct BlockLines<'a> {
    block: &'a [u8],
    pos: usize,
}

impl<'a> BlockLines<'a> {
    pub(crate) fn new(block: &'a [u8]) -> BlockLines<'a> {
        BlockLines { block, pos: 0 }
    }
}

impl<'a> Iterator for BlockLines<'a> {
    type Item = &'a [u8];

    fn next(&mut self) -> Option<&'a [u8]> {
        let rest = &self.block[self.pos..];
        if rest.is_empty() {
            return None;
        }
        match find_line_end(rest) {
            Some(k) => {
                let mut next = self.pos + k + 1;
                if rest[k] == b'\r' && self.block.get(next) == Some(&b'\n') {
                    next += 1;
                }
                self.pos = next;
                Some(&rest[..k])
            }
            None => {
                self.pos = self.block.len();
                Some(rest)
            }
        }
    }
}

/// Cuts a block of whole lines into about `parts` pieces of whole lines.
pub(crate) fn split_lines(block: &[u8], parts: usize) -> Vec<&[u8]> {
    let mut pieces = Vec::with_capacity(parts);
    let target = block.len() / parts.max(1) + 1;
    let mut start = 0;
    while start < block.len() {
        let nominal = start + target;
        if nominal >= block.len() {
            pieces.push(&block[start..]);
            break;
        }
        match find_line_end(&block[nominal..]) {
            Some(k) => {
                let mut end = nominal + k + 1;
                if block[end - 1] == b'\r' && block.get(end) == Some(&b'\n') {
                    end += 1;
                }
                pieces.push(&block[start..end]);
                start = end;
            }
            None => {
                pieces.push(&block[start..]);
                break;
            }
        }
    }
    pieces
}

/// The first `\n` or `\r` in `s`, eight bytes at a time.
#[inline]
fn find_line_end(s: &[u8]) -> Option<usize> {
    const ONES: u64 = 0x0101_0101_0101_0101;
    const HIGH: u64 = 0x8080_8080_8080_8080;
    let mut i = 0;
    while let Some(chunk) = s.get(i..i + 8) {
        let v = u64::from_le_bytes(chunk.try_into().unwrap_or_default());
        // A zero byte in x sets the high bit of its byte in (x - ONES) & !x; higher bytes may
        // be set spuriously by the borrow, but the lowest set bit is always a true match.
        let lf = v ^ (ONES * u64::from(b'\n'));
        let cr = v ^ (ONES * u64::from(b'\r'));
        let hits = (lf.wrapping_sub(ONES) & !lf | cr.wrapping_sub(ONES) & !cr) & HIGH;
        if hits != 0 {
            return Some(i + hits.trailing_zeros() as usize / 8);
        }
        i += 8;
    }
    s[i..]
        .iter()
        .position(|&b| b == b'\n' || b == b'\r')
        .map(|k| i + k)
}

/// Whether a line holds no data: only whitespace, or a `#` comment.
pub(crate) fn is_skipped(line: &[u8]) -> bool {
    match line.iter().find(|b| !b.is_ascii_whitespace()) {
        None => true,
        Some(&b) => b == b'#',
    }
}

/// Whether `b` is whitespace around a field: ASCII whitespace, except the delimiter itself
/// (a tab in tab-separated files).
#[inline]
fn is_space<const D: u8>(b: u8) -> bool {
    b.is_ascii_whitespace() && b != D
}

fn trim<const D: u8>(mut s: &[u8]) -> &[u8] {
    while let [first, rest @ ..] = s {
        if is_space::<D>(*first) {
            s = rest;
        } else {
            break;
        }
    }
    while let [rest @ .., last] = s {
        if is_space::<D>(*last) {
            s = rest;
        } else {
            break;
        }
    }
    s
}

/// The field delimiters a recording may use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Delimiter {
    /// `,`
    Comma,
    /// `;` (spreadsheets in locales with a decimal comma; `1,5` then reads as 1.5)
    Semicolon,
    /// a tab character
    Tab,
    /// `|`
    Pipe,
}

impl Delimiter {
    /// Every delimiter, in the order detection prefers them on a tie.
    pub const ALL: [Delimiter; 4] = [
        Delimiter::Comma,
        Delimiter::Semicolon,
        Delimiter::Tab,
        Delimiter::Pipe,
    ];

    /// The delimiter's byte.
    pub fn byte(self) -> u8 {
        match self {
            Delimiter::Comma => b',',
            Delimiter::Semicolon => b';',
            Delimiter::Tab => b'\t',
            Delimiter::Pipe => b'|',
        }
    }

    /// The name used on the command line: `comma`, `semicolon`, `tab`, `pipe`.
    pub fn name(self) -> &'static str {
        match self {
            Delimiter::Comma => "comma",
            Delimiter::Semicolon => "semicolon",
            Delimiter::Tab => "tab",
            Delimiter::Pipe => "pipe",
        }
    }

    /// A delimiter by name (`comma`, `semicolon`, `tab`, `pipe`, any case) or as the
    /// character itself (`,`, `;`, `|`, a tab, or `\t` written out).
    pub fn parse(text: &str) -> Option<Delimiter> {
        let lower = text.to_ascii_lowercase();
        Delimiter::ALL.into_iter().find(|d| {
            lower == d.name()
                || (text.len() == 1 && text.as_bytes()[0] == d.byte())
                || (*d == Delimiter::Tab && text == "\\t")
        })
    }

    /// The delimiter of a header line: the one that occurs most often outside double
    /// quotes, comma on a tie; comma when none occurs (a one-column header).
    pub fn detect(header: &[u8]) -> Delimiter {
        let mut counts = [0usize; 4];
        let mut quoted = false;
        for &b in header {
            if b == b'"' {
                quoted = !quoted;
            } else if !quoted {
                for (k, d) in Delimiter::ALL.iter().enumerate() {
                    if b == d.byte() {
                        counts[k] += 1;
                    }
                }
            }
        }
        let mut best = 0;
        for k in 1..counts.len() {
            if counts[k] > counts[best] {
                best = k;
            }
        }
        Delimiter::ALL[best]
    }
}

impl std::fmt::Display for Delimiter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Calls `$f::<byte>(args)` with the delimiter's byte as a const generic argument, so that
/// every delimiter gets the comma path's code with its own constant.
macro_rules! with_delimiter {
    ($d:expr, $f:ident ( $($arg:expr),* )) => {
        match $d {
            $crate::text::Delimiter::Comma => $f::<b','>($($arg),*),
            $crate::text::Delimiter::Semicolon => $f::<b';'>($($arg),*),
            $crate::text::Delimiter::Tab => $f::<b'\t'>($($arg),*),
            $crate::text::Delimiter::Pipe => $f::<b'|'>($($arg),*),
        }
    };
}
pub(crate) use with_delimiter;

/// Fields that mean "no value" in the files loggers, pandas, R and spreadsheets write
/// (besides `NaN`, which is a number): empty, `NA`, `N/A`, `null`, `None` (any case).
#[inline]
pub(crate) fn is_missing(field: &[u8]) -> bool {
    match field.len() {
        0 => true,
        2 => field.eq_ignore_ascii_case(b"na"),
        3 => field.eq_ignore_ascii_case(b"n/a"),
        4 => field.eq_ignore_ascii_case(b"null") || field.eq_ignore_ascii_case(b"none"),
        _ => false,
    }
}

/// A number written with a decimal comma (`-1,25e-3`), in a file whose delimiter is not
/// the comma: the value and the exponent of its last digit. Copied to the stack with the
/// comma made a point; `None` when the field is not such a number.
pub(crate) fn parse_decimal_comma(field: &[u8]) -> Option<(f64, i32)> {
    const MAX: usize = 64;
    if field.len() > MAX || field.iter().filter(|&&b| b == b',').count() != 1 {
        return None;
    }
    if field.contains(&b'.') {
        return None;
    }
    let mut buf = [0u8; MAX];
    for (k, &b) in field.iter().enumerate() {
        buf[k] = if b == b',' { b'.' } else { b };
    }
    parse_number(&buf[..field.len()])
}

/// The fields of one line: split at commas, trimmed of ASCII whitespace, unquoted. A quoted
/// field keeps a doubled quote `""` as it is (numbers never hold one); text after a closing
/// quote and before the next comma is ignored; an unclosed quote runs to the end of the line.
pub(crate) struct Fields<'a> {
    line: &'a [u8],
    pos: usize,
    done: bool,
    delimiter: Delimiter,
}

impl<'a> Fields<'a> {
    pub(crate) fn new(line: &'a [u8]) -> Fields<'a> {
        Fields::with_delimiter(line, Delimiter::Comma)
    }

    pub(crate) fn with_delimiter(line: &'a [u8], delimiter: Delimiter) -> Fields<'a> {
        Fields {
            line,
            pos: 0,
            done: false,
            delimiter,
        }
    }
}

impl<'a> Iterator for Fields<'a> {
    type Item = &'a [u8];

    fn next(&mut self) -> Option<&'a [u8]> {
        if self.done {
            return None;
        }
        let (line, pos) = (self.line, self.pos);
        let (field, next) = with_delimiter!(self.delimiter, field_at(line, pos));
        match next {
            Some(p) => self.pos = p,
            None => self.done = true,
        }
        Some(field)
    }
}

/// The field starting at byte `i` of `line` (trimmed, unquoted as [`Fields`] describes) and
/// where the next field starts, or `None` when this is the last field.
pub(crate) fn field_at<const D: u8>(line: &[u8], mut i: usize) -> (&[u8], Option<usize>) {
    while i < line.len() && is_space::<D>(line[i]) {
        i += 1;
    }
    if i < line.len() && line[i] == b'"' {
        let start = i + 1;
        let mut j = start;
        let close = loop {
            match line[j..].iter().position(|&b| b == b'"') {
                None => break None,
                Some(k) if line.get(j + k + 1) == Some(&b'"') => j += k + 2,
                Some(k) => break Some(j + k),
            }
        };
        let Some(q) = close else {
            return (trim::<D>(&line[start..]), None);
        };
        let next = line[q + 1..]
            .iter()
            .position(|&b| b == D)
            .map(|k| q + 1 + k + 1);
        (trim::<D>(&line[start..q]), next)
    } else {
        match line[i..].iter().position(|&b| b == D) {
            Some(k) => (trim::<D>(&line[i..i + k]), Some(i + k + 1)),
            None => (trim::<D>(&line[i..]), None),
        }
    }
}

/// Where the field after the one starting at byte `i` starts, or `None` at the last field.
#[inline]
pub(crate) fn skip_field<const D: u8>(line: &[u8], i: usize) -> Option<usize> {
    let rest = &line[i..];
    // A quote anywhere in the field needs the quote-aware path; plain fields only a
    // delimiter.
    match rest.iter().position(|&b| b == D || b == b'"') {
        Some(k) if rest[k] == D => Some(i + k + 1),
        Some(_) => field_at::<D>(line, i).1,
        None => None,
    }
}

/// A parsed number field: the value with the decimal exponent of its last printed digit,
/// and where the next field starts (`None` after the last field).
pub(crate) type NumberField = ((f64, i32), Option<usize>);

/// The number in the field starting at byte `i`, with the decimal exponent of its last
/// printed digit, and where the next field starts; or the field's text when it is not a
/// number. Plain decimal fields are parsed in place, without finding the field first.
#[inline]
pub(crate) fn number_field<const D: u8>(line: &[u8], i: usize) -> Result<NumberField, &[u8]> {
    let mut j = i;
    while j < line.len() && (line[j] == b' ' || (line[j] == b'\t' && D != b'\t')) {
        j += 1;
    }
    let (value, used) = match scan_number(&line[j..]) {
        Scan::Fast(value, last_digit, used) => (Some((value, last_digit)), used),
        Scan::Plain(last_digit, used) => {
            (std_parse(&line[j..j + used]).map(|v| (v, last_digit)), used)
        }
        Scan::Other => (None, 0),
    };
    if let Some(value) = value {
        let mut k = j + used;
        while k < line.len() && (line[k] == b' ' || (line[k] == b'\t' && D != b'\t')) {
            k += 1;
        }
        if k == line.len() {
            return Ok((value, None));
        }
        if line[k] == D {
            return Ok((value, Some(k + 1)));
        }
    }
    let (field, next) = field_at::<D>(line, i);
    match parse_number(field) {
        Some(v) => Ok((v, next)),
        None => Err(field),
    }
}

/// Exact powers of ten up to 1e22, the largest exactly representable in an f64.
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// A number in Rust's `f64` syntax and the decimal exponent of its last printed digit (the
/// printed resolution is 10^that: `0.000039` -> -6, `3.90625e-05` -> -10, `12` -> 0).
///
/// Accepts exactly what `str::parse::<f64>` accepts and returns the same value, bit for
/// bit: Clinger's fast path where it applies (see [`scan_number`]), the standard library's
/// parser otherwise.
pub(crate) fn parse_number(s: &[u8]) -> Option<(f64, i32)> {
    match scan_number(s) {
        Scan::Fast(value, last_digit, used) if used == s.len() => Some((value, last_digit)),
        Scan::Plain(last_digit, used) if used == s.len() => Some((std_parse(s)?, last_digit)),
        _ => Some((std_parse(s)?, last_digit_exponent(s))),
    }
}

fn std_parse(s: &[u8]) -> Option<f64> {
    std::str::from_utf8(s).ok()?.parse::<f64>().ok()
}

/// The decimal exponent of the last printed digit of a number in plain or exponent
/// notation; 0 for anything else (`inf`, `nan`).
fn last_digit_exponent(s: &[u8]) -> i32 {
    let (mantissa, exponent) = match s.iter().position(|&b| b == b'e' || b == b'E') {
        Some(i) => (
            &s[..i],
            std::str::from_utf8(&s[i + 1..])
                .ok()
                .and_then(|e| e.parse::<i32>().ok())
                .unwrap_or(0),
        ),
        None => (s, 0),
    };
    let fraction = match mantissa.iter().position(|&b| b == b'.') {
        Some(i) => mantissa.len() - i - 1,
        None => 0,
    };
    exponent.saturating_sub(i32::try_from(fraction).unwrap_or(i32::MAX))
}

/// What [`scan_number`] found at the start of a byte string.
pub(crate) enum Scan {
    /// The value, the decimal exponent of the last printed digit, the bytes used.
    Fast(f64, i32, usize),
    /// A plain decimal outside the fast path: the exponent of the last digit, bytes used.
    Plain(i32, usize),
    /// No plain decimal here (`inf`, `nan`, garbage, a huge exponent).
    Other,
}

/// Eight ASCII digits at the start of `s` as their value, or `None` when the next eight
/// bytes are not all digits. One load, a range check and three multiplications instead of
/// eight multiply-adds: pairs of digits are combined, then pairs of pairs, then halves.
#[inline]
fn eight_digits(s: &[u8]) -> Option<u64> {
    let chunk: [u8; 8] = s.get(..8)?.try_into().ok()?;
    let v = u64::from_le_bytes(chunk);
    // A byte is a digit when adding 0x46 leaves it below 0x80 (it is <= '9') and
    // subtracting 0x30 does not wrap (it is >= '0'); a wrap shows in some high bit.
    let above = v.wrapping_add(0x4646_4646_4646_4646);
    let digits = v.wrapping_sub(0x3030_3030_3030_3030);
    if (above | digits) & 0x8080_8080_8080_8080 != 0 {
        return None;
    }
    // Little-endian: byte 0 is the most significant digit. Each step merges neighbours:
    // 8 values of 0..9 -> 4 of 0..99 -> 2 of 0..9999 -> 1.
    let pairs = (digits.wrapping_mul(10) + (digits >> 8)) & 0x00FF_00FF_00FF_00FF;
    let quads = (pairs.wrapping_mul(100) + (pairs >> 16)) & 0x0000_FFFF_0000_FFFF;
    Some((quads.wrapping_mul(10_000) + (quads >> 32)) & 0xFFFF_FFFF)
}

/// Digits from `s[i..]` appended to `mantissa` (wrapping: the caller counts digits).
#[inline]
fn digits(s: &[u8], mut i: usize, mut mantissa: u64) -> (usize, u64) {
    while let Some(d) = eight_digits(&s[i..]) {
        mantissa = mantissa.wrapping_mul(100_000_000).wrapping_add(d);
        i += 8;
    }
    while i < s.len() && s[i].is_ascii_digit() {
        mantissa = mantissa
            .wrapping_mul(10)
            .wrapping_add(u64::from(s[i] - b'0'));
        i += 1;
    }
    (i, mantissa)
}

/// Reads a plain decimal (`[+-]digits[.digits][(e|E)[+-]digits]`) at the start of `s`.
///
/// Clinger's fast path applies to at most 19 significant digits with a mantissa up to
/// 2^53 and a decimal exponent within +-22: then the mantissa and the power of ten are
/// exact doubles and one multiplication or division rounds correctly, so the value is the
/// standard parser's, bit for bit. Otherwise the caller hands the text to the standard
/// parser ([`Scan::Plain`], [`Scan::Other`]).
///
/// Always inlined: it is most of the parse, and with one parser per delimiter the compiler
/// stopped inlining it on its own (12 % more instructions per row).
#[inline(always)]
pub(crate) fn scan_number(s: &[u8]) -> Scan {
    let n = s.len();
    let mut i = 0;
    let negative = match s.first() {
        Some(b'-') => {
            i = 1;
            true
        }
        Some(b'+') => {
            i = 1;
            false
        }
        _ => false,
    };
    let digits_start = i;
    let (end, mut mantissa) = digits(s, i, 0);
    i = end;
    let mut total = i - digits_start;
    let mut fraction_digits = 0usize;
    if i < n && s[i] == b'.' {
        let (end, m) = digits(s, i + 1, mantissa);
        fraction_digits = end - (i + 1);
        total += fraction_digits;
        mantissa = m;
        i = end;
    }
    if total == 0 {
        return Scan::Other;
    }
    let mantissa_end = i;
    let mut explicit: i32 = 0;
    if i < n && (s[i] == b'e' || s[i] == b'E') {
        i += 1;
        let exp_negative = match s.get(i) {
            Some(b'-') => {
                i += 1;
                true
            }
            Some(b'+') => {
                i += 1;
                false
            }
            _ => false,
        };
        let start = i;
        while i < n && s[i].is_ascii_digit() {
            // Four digits is beyond any double's exponent; longer ones go to the std parser.
            if i - start >= 4 {
                return Scan::Other;
            }
            explicit = explicit * 10 + i32::from(s[i] - b'0');
            i += 1;
        }
        if i == start {
            return Scan::Other;
        }
        if exp_negative {
            explicit = -explicit;
        }
    }
    let Ok(fraction) = i32::try_from(fraction_digits) else {
        return Scan::Other;
    };
    let last_digit = explicit - fraction;
    // Leading zeros do not count against the 19 digits that fit a u64; with more than 19
    // digits in all, count the significant ones before trusting the wrapped mantissa.
    let fits = total <= 19
        || s[digits_start..mantissa_end]
            .iter()
            .filter(|b| b.is_ascii_digit())
            .skip_while(|&&b| b == b'0')
            .count()
            <= 19;
    if !fits || mantissa > 1 << 53 || !(-22..=22).contains(&last_digit) {
        return Scan::Plain(last_digit, i);
    }
    let m = mantissa as f64;
    let v = if last_digit >= 0 {
        m * POW10[last_digit as usize]
    } else {
        m / POW10[(-last_digit) as usize]
    };
    Scan::Fast(if negative { -v } else { v }, last_digit, i)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fields(line: &str) -> Vec<String> {
        Fields::new(line.as_bytes())
            .map(|f| String::from_utf8_lossy(f).into_owned())
            .collect()
    }

    #[test]
    fn fields_split_trim_and_unquote() {
        assert_eq!(fields("a,b,c"), ["a", "b", "c"]);
        assert_eq!(fields(" a , b ,c "), ["a", "b", "c"]);
        assert_eq!(fields("a,,c,"), ["a", "", "c", ""]);
        assert_eq!(fields("\"1.5\", \" 2 \" ,3"), ["1.5", "2", "3"]);
        assert_eq!(fields("\"a,b\",c"), ["a,b", "c"]);
        assert_eq!(fields("\"a\"\"b\",c"), ["a\"\"b", "c"]);
        assert_eq!(fields("\"open,c"), ["open,c"]);
        assert_eq!(fields("\"x\"junk,c"), ["x", "c"]);
        assert_eq!(fields(""), [""]);
    }

    #[test]
    fn lines_and_line_numbers() {
        let text = "a\nb\r\nc\rd\n\ne";
        let mut r = LineReader::new(text.as_bytes());
        let mut got = Vec::new();
        while let Some((n, l)) = r.next_line().unwrap() {
            got.push((n, String::from_utf8_lossy(l).into_owned()));
        }
        let want: Vec<(u64, String)> = [(1, "a"), (2, "b"), (3, "c"), (4, "d"), (5, ""), (6, "e")]
            .into_iter()
            .map(|(n, s)| (n, s.to_string()))
            .collect();
        assert_eq!(got, want);
    }

    /// Lines of any text, by blocks of any size cut into any number of pieces, are the
    /// lines `next_line` gives, with the same count.
    fn lines_by_blocks(text: &[u8], min_bytes: usize, parts: usize) -> Vec<Vec<u8>> {
        let mut r = LineReader::new(text);
        let mut out = Vec::new();
        while let Some(block) = r.next_block(min_bytes).unwrap() {
            for piece in split_lines(block, parts) {
                out.extend(BlockLines::new(piece).map(<[u8]>::to_vec));
            }
        }
        out
    }

    fn lines_one_by_one(text: &[u8]) -> Vec<Vec<u8>> {
        let mut r = LineReader::new(text);
        let mut out = Vec::new();
        while let Some((_, l)) = r.next_line().unwrap() {
            out.push(l.to_vec());
        }
        out
    }

    proptest::proptest! {
        #![proptest_config(proptest::test_runner::Config {
            cases: 2048,
            failure_persistence: None,
            ..Default::default()
        })]

        #[test]
        fn blocks_hold_the_same_lines(
            text in proptest::collection::vec(proptest::sample::select(&[b'a', b'b', b',', b'\n', b'\r'][..]), 0..300),
            min_bytes in 1usize..40,
            parts in 1usize..5,
        ) {
            proptest::prop_assert_eq!(lines_by_blocks(&text, min_bytes, parts), lines_one_by_one(&text));
        }
    }

    #[test]
    fn eight_digits_checks_every_byte() {
        // Every byte value at every position, the others digits: accepted exactly when the
        // byte is a digit, and then the value is the decimal one.
        for pos in 0..8 {
            for byte in 0..=255u8 {
                let mut chunk = *b"73950162";
                chunk[pos] = byte;
                let got = eight_digits(&chunk);
                if byte.is_ascii_digit() {
                    let want: u64 = std::str::from_utf8(&chunk).unwrap().parse().unwrap();
                    assert_eq!(got, Some(want), "{chunk:?}");
                } else {
                    assert_eq!(got, None, "{chunk:?}");
                }
            }
        }
        assert_eq!(eight_digits(b"00000000"), Some(0));
        assert_eq!(eight_digits(b"99999999"), Some(99_999_999));
        assert_eq!(eight_digits(b"1234567"), None, "too short");
    }

    proptest::proptest! {
        #![proptest_config(proptest::test_runner::Config {
            cases: 4096,
            failure_persistence: None,
            ..Default::default()
        })]

        /// The fast paths give the standard parser's verdict and value, bit for bit, on
        /// strings of number characters (most of them numbers, many just outside the fast
        /// path: 17-20 digits, exponents near +-22, leading zeros).
        #[test]
        fn parse_number_is_std_parse(text in "[+-]?[0-9]{0,21}(\\.[0-9]{0,21})?([eE][+-]?[0-9]{1,5})?|[-+.eE0-9a-z]{0,12}") {
            let want = text.parse::<f64>().ok();
            let got = parse_number(text.as_bytes()).map(|(v, _)| v);
            proptest::prop_assert_eq!(got.map(f64::to_bits), want.map(f64::to_bits), "{}", text);
            // In place, inside a line, the same.
            let line = format!("x,{text} ,y");
            let in_place = number_field::<b','>(line.as_bytes(), 2).ok().map(|(v, _)| v.0.to_bits());
            proptest::prop_assert_eq!(in_place, want.map(f64::to_bits), "{}", line);
        }

        /// Random doubles printed the two ways recordings print them.
        #[test]
        fn printed_doubles_read_back(x in proptest::num::f64::ANY) {
            for text in [format!("{x}"), format!("{x:e}"), format!("{x:.6}")] {
                let want = text.parse::<f64>().ok().map(f64::to_bits);
                let got = parse_number(text.as_bytes()).map(|(v, _)| v.to_bits());
                proptest::prop_assert_eq!(got, want, "{}", text);
            }
        }

        /// The word-at-a-time line end search agrees with a byte loop.
        #[test]
        fn line_end_search(bytes in proptest::collection::vec(proptest::sample::select(&[b'a', b'\n', b'\r', 0x0a ^ 0x80, 0x0d ^ 0x80, 0, 0xff, 0x8a, 0x8d][..]), 0..40)) {
            let want = bytes.iter().position(|&b| b == b'\n' || b == b'\r');
            proptest::prop_assert_eq!(find_line_end(&bytes), want);
        }
    }

    #[test]
    fn resolution_of_printed_numbers() {
        for (text, exp) in [
            ("0.000039", -6),
            ("3.90625e-05", -10),
            ("12", 0),
            ("1.5E3", 2),
            ("-2.25", -2),
            ("0.30000000000000004", -17),
        ] {
            assert_eq!(parse_number(text.as_bytes()).unwrap().1, exp, "{text}");
        }
    }
}
