//! A reader that turns every line ending (`\r\n`, and a lone `\r`) into `\n`, so that the CSV
//! reader's line numbers are the file's lines whatever system wrote it. The `csv` crate counts `\n`
//! only and dates a record from the byte after the previous record's terminator, which for `\r\n` is
//! the `\n`: without this every line number of a Windows file was one too low.

use std::io::Read;

pub struct UnixNewlines<R> {
    inner: R,
    /// The last byte read was a `\r`, already given out as `\n`: a `\n` right after it is dropped.
    after_cr: bool,
}

impl<R: Read> UnixNewlines<R> {
    pub fn new(inner: R) -> UnixNewlines<R> {
        UnixNewlines {
            inner,
            after_cr: false,
        }
    }
}

impl<R: Read> Read for UnixNewlines<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        if buf.is_empty() {
            return Ok(0);
        }
        loop {
            let n = self.inner.read(buf)?;
            if n == 0 {
                return Ok(0);
            }
            let mut kept = 0;
            for i in 0..n {
                let b = buf[i];
                let skip = b == b'\n' && self.after_cr;
                self.after_cr = b == b'\r';
                if !skip {
                    buf[kept] = if b == b'\r' { b'\n' } else { b };
                    kept += 1;
                }
            }
            // A read of a lone `\n` after a `\r` gives nothing: read on, as 0 would mean the end.
            if kept > 0 {
                return Ok(kept);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reads `bytes` through [`UnixNewlines`] `chunk` bytes at a time.
    fn normalised(bytes: &[u8], chunk: usize) -> Vec<u8> {
        let mut reader = UnixNewlines::new(bytes);
        let mut out = Vec::new();
        let mut buf = vec![0; chunk];
        loop {
            let n = reader.read(&mut buf).unwrap();
            if n == 0 {
                return out;
            }
            out.extend_from_slice(&buf[..n]);
        }
    }

    #[test]
    fn every_line_ending_becomes_one_newline_whatever_the_chunks() {
        let text = b"a,b\r\n1,2\r\n\r\n3,4\r5,6\n7,8\r\n";
        for chunk in [1, 2, 3, 64] {
            assert_eq!(
                normalised(text, chunk),
                b"a,b\n1,2\n\n3,4\n5,6\n7,8\n",
                "chunk {chunk}"
            );
        }
        assert_eq!(normalised(b"x\ny", 1), b"x\ny");
    }
}
