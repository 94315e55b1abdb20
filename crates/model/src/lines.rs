//! Line and column of byte offsets, for many offsets into one source.
//!
//! [`LineIndex::new`] reads the source once, recording where every line starts and, every
//! [`BLOCK`] bytes, how many characters precede that point. A query then costs a binary search
//! over the line starts and a scan of at most [`BLOCK`] bytes, however long the source or its
//! lines: reporting `k` problems in a source of `s` bytes takes `O(s + k (log s + BLOCK))`,
//! where scanning from the start for every problem took `O(k s)`.

/// Bytes between two character-count checkpoints.
pub(crate) const BLOCK: usize = 256;

/// Line starts and character-count checkpoints of one source.
pub(crate) struct LineIndex<'a> {
    source: &'a str,
    /// Byte offset of the start of every line; `starts[0] = 0`.
    starts: Vec<usize>,
    /// `chars[b]`: characters in `source[..b * BLOCK]`.
    chars: Vec<usize>,
    /// Bytes scanned by queries so far (to test the bound).
    #[cfg(test)]
    scanned: std::cell::Cell<usize>,
}

/// Whether `b` starts a character: every byte of UTF-8 text but the continuation bytes
/// `10xxxxxx`. The characters of a byte range are the bytes in it that start one.
fn starts_char(b: u8) -> bool {
    b & 0xC0 != 0x80
}

impl<'a> LineIndex<'a> {
    /// Indexes `source` in one pass.
    pub(crate) fn new(source: &'a str) -> LineIndex<'a> {
        let bytes = source.as_bytes();
        let mut starts = vec![0];
        let mut chars = Vec::with_capacity(bytes.len() / BLOCK + 1);
        let mut count = 0;
        for (i, &b) in bytes.iter().enumerate() {
            if i.is_multiple_of(BLOCK) {
                chars.push(count);
            }
            count += usize::from(starts_char(b));
            if b == b'\n' {
                starts.push(i + 1);
            }
        }
        if bytes.len().is_multiple_of(BLOCK) {
            chars.push(count);
        }
        LineIndex {
            source,
            starts,
            chars,
            #[cfg(test)]
            scanned: std::cell::Cell::new(0),
        }
    }

    /// Characters in `source[..offset]` (`offset` a character boundary).
    fn chars_before(&self, offset: usize) -> usize {
        let block = offset / BLOCK;
        let from = block * BLOCK;
        #[cfg(test)]
        self.scanned.set(self.scanned.get() + (offset - from));
        let tail = self.source.as_bytes()[from..offset]
            .iter()
            .filter(|&&b| starts_char(b))
            .count();
        self.chars[block] + tail
    }

    /// 1-based line and column (in characters) of byte `offset`; offsets past the end or
    /// inside a character are clamped, as in `toml_front::line_col`.
    pub(crate) fn line_col(&self, offset: usize) -> (usize, usize) {
        let mut offset = offset.min(self.source.len());
        while offset > 0 && !self.source.is_char_boundary(offset) {
            offset -= 1;
        }
        // The last line start at or before `offset`.
        let line = self.starts.partition_point(|&s| s <= offset);
        let start = self.starts[line - 1];
        let column = self.chars_before(offset) - self.chars_before(start) + 1;
        (line, column)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The definition: count lines and characters from the start.
    fn naive(source: &str, offset: usize) -> (usize, usize) {
        let mut offset = offset.min(source.len());
        while offset > 0 && !source.is_char_boundary(offset) {
            offset -= 1;
        }
        let before = &source[..offset];
        let line = before.matches('\n').count() + 1;
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        (line, before[line_start..].chars().count() + 1)
    }

    #[test]
    fn agrees_with_counting_from_the_start_at_every_offset() {
        // Multi-byte characters across block boundaries, empty lines, a long line, CRLF.
        let mut source = String::from("ä\n\nname = \"Ärmchen\"\r\n");
        source.push_str(&"αβγ = 1 # ünïcödé\n".repeat(40));
        source.push_str(&"x".repeat(3 * BLOCK + 7));
        source.push_str("€𝄞\n");
        let index = LineIndex::new(&source);
        for offset in 0..=source.len() + 3 {
            assert_eq!(
                index.line_col(offset),
                naive(&source, offset),
                "at {offset}"
            );
        }
        for empty in ["", "\n", &"a".repeat(BLOCK)] {
            let index = LineIndex::new(empty);
            for offset in 0..=empty.len() {
                assert_eq!(index.line_col(offset), naive(empty, offset));
            }
        }
    }

    /// The work per query is bounded by the block size, not by the source: 100 000 queries
    /// into a 1 MB source, all on one line (the worst case for a column count), scan at most
    /// two blocks each.
    #[test]
    fn a_query_scans_at_most_two_blocks() {
        let source = "{mass = 1}, ".repeat(100_000);
        let index = LineIndex::new(&source);
        let queries = 100_000;
        for k in 0..queries {
            let offset = k * 12 + 1;
            assert_eq!(index.line_col(offset), (1, offset + 1));
        }
        assert!(index.scanned.get() <= queries * 2 * BLOCK);
        assert!(source.len() > 1_000_000);
    }
}
