//! ESRI ASCII grids (`.asc`): a header of `key value` lines — `ncols`, `nrows`,
//! `xllcorner`|`xllcenter`, `yllcorner`|`yllcenter`, `cellsize` (or `dx` and `dy`),
//! optionally `NODATA_value` — then `nrows` rows of `ncols` heights, row 0 the
//! northern one. Pure: parses from any reader, streaming, with memory bounded by
//! the post count checked before allocation.

use super::grid::{check_georef, check_size, DemCrs, DemGrid};
use super::DemError;
use std::io::BufRead;

/// Longest token accepted (a number or a key).
const MAX_TOKEN: usize = 64;

/// Whitespace-separated tokens of a reader, each at most [`MAX_TOKEN`] bytes.
struct Tokens<R> {
    r: R,
    tok: Vec<u8>,
    line: u64,
}

impl<R: BufRead> Tokens<R> {
    fn next(&mut self) -> Result<Option<&str>, DemError> {
        self.tok.clear();
        loop {
            let buf = self.r.fill_buf()?;
            if buf.is_empty() {
                break;
            }
            let mut used = 0;
            let mut done = false;
            for &b in buf {
                used += 1;
                if b.is_ascii_whitespace() {
                    if b == b'\n' {
                        self.line += 1;
                    }
                    if !self.tok.is_empty() {
                        done = true;
                        break;
                    }
                } else {
                    if self.tok.len() >= MAX_TOKEN {
                        return Err(DemError::Ascii(format!(
                            "line {}: a token longer than {MAX_TOKEN} bytes",
                            self.line + 1
                        )));
                    }
                    self.tok.push(b);
                }
            }
            self.r.consume(used);
            if done {
                break;
            }
        }
        if self.tok.is_empty() {
            return Ok(None);
        }
        std::str::from_utf8(&self.tok)
            .map(Some)
            .map_err(|_| DemError::Ascii(format!("line {}: a token is not text", self.line + 1)))
    }
}

fn number(tok: &str, what: &str, line: u64) -> Result<f64, DemError> {
    tok.parse::<f64>()
        .map_err(|_| DemError::Ascii(format!("line {line}: {what} `{tok}` is not a number")))
}

/// Parses an ESRI ASCII grid. The CRS is [`DemCrs::Unstated`] (the format has
/// none; a `.prj` beside the file is read by [`super::file`]).
pub fn parse_ascii_grid(reader: impl BufRead) -> Result<DemGrid, DemError> {
    let mut t = Tokens {
        r: reader,
        tok: Vec::new(),
        line: 0,
    };
    let (mut ncols, mut nrows) = (None, None);
    let (mut xll, mut yll) = (None::<(f64, bool)>, None::<(f64, bool)>);
    let (mut cellsize, mut dx, mut dy, mut nodata) = (None, None, None, None);
    // Header: `key value` pairs until the first token that is a number.
    let first = loop {
        let Some(tok) = t.next()? else {
            return Err(DemError::Ascii("the file ends inside the header".into()));
        };
        if tok.as_bytes()[0].is_ascii_digit() || tok.starts_with(['-', '+', '.']) {
            break tok.to_string();
        }
        let key = tok.to_ascii_lowercase();
        let line = t.line + 1;
        let Some(v) = t.next()? else {
            return Err(DemError::Ascii(format!(
                "line {line}: header key `{key}` has no value"
            )));
        };
        let v = number(v, &key, line)?;
        let slot = match key.as_str() {
            "ncols" => &mut ncols,
            "nrows" => &mut nrows,
            "xllcorner" | "xllcenter" | "xllcentre" => {
                if xll.replace((v, key != "xllcorner")).is_some() {
                    return Err(DemError::Ascii(format!("line {line}: x given twice")));
                }
                continue;
            }
            "yllcorner" | "yllcenter" | "yllcentre" => {
                if yll.replace((v, key != "yllcorner")).is_some() {
                    return Err(DemError::Ascii(format!("line {line}: y given twice")));
                }
                continue;
            }
            "cellsize" => &mut cellsize,
            "dx" => &mut dx,
            "dy" => &mut dy,
            "nodata_value" => &mut nodata,
            _ => {
                return Err(DemError::Ascii(format!(
                    "line {line}: unknown header key `{key}` (expected ncols, nrows, \
                     xllcorner|xllcenter, yllcorner|yllcenter, cellsize, NODATA_value)"
                )))
            }
        };
        if slot.replace(v).is_some() {
            return Err(DemError::Ascii(format!("line {line}: `{key}` given twice")));
        }
    };
    let count = |v: Option<f64>, key: &str| -> Result<u64, DemError> {
        let v = v.ok_or_else(|| DemError::Ascii(format!("the header has no `{key}`")))?;
        if v.fract() != 0.0 || !(0.0..=f64::from(u32::MAX)).contains(&v) {
            return Err(DemError::Ascii(format!("`{key}` {v} is not a count")));
        }
        Ok(v as u64)
    };
    let (nc, nr) = (count(ncols, "ncols")?, count(nrows, "nrows")?);
    check_size(nc, nr).map_err(DemError::Ascii)?;
    let (sx, sy) = match (cellsize, dx, dy) {
        (Some(c), None, None) => (c, c),
        (None, Some(x), Some(y)) => (x, y),
        _ => {
            return Err(DemError::Ascii(
                "the header needs `cellsize` (or both `dx` and `dy`, not with it)".into(),
            ))
        }
    };
    let (x0, xc) = xll.ok_or_else(|| DemError::Ascii("the header has no xllcorner".into()))?;
    let (y0, yc) = yll.ok_or_else(|| DemError::Ascii("the header has no yllcorner".into()))?;
    check_georef(x0, y0, sx, sy).map_err(DemError::Ascii)?;
    let x_first = if xc { x0 } else { x0 + 0.5 * sx };
    let y_south = if yc { y0 } else { y0 + 0.5 * sy };
    let y_first = y_south + (nr as f64 - 1.0) * sy;
    let n = (nc * nr) as usize;
    let mut z = Vec::with_capacity(n);
    let nodata_f32 = nodata.map(|v| v as f32);
    let mut tok = Some(first);
    for k in 0..n {
        let Some(s) = tok.take() else {
            return Err(DemError::Ascii(format!(
                "the file ends after {k} of {n} heights ({nc} × {nr} posts)"
            )));
        };
        let (r, c) = (k as u64 / nc, k as u64 % nc);
        let v = s
            .parse::<f64>()
            .map_err(|_| DemError::Ascii(format!("row {r}, column {c}: `{s}` is not a number")))?;
        let is_nodata =
            nodata.is_some_and(|d| v == d || (v as f32) == nodata_f32.unwrap_or(f32::NAN));
        if is_nodata || v.is_nan() {
            z.push(f32::NAN);
        } else if v.abs() > super::MAX_HEIGHT {
            return Err(DemError::Ascii(format!(
                "row {r}, column {c}: height {v} is beyond ±{} (an undeclared NODATA value?)",
                super::MAX_HEIGHT
            )));
        } else {
            z.push(v as f32);
        }
        if k + 1 < n {
            tok = t.next()?.map(str::to_string);
        }
    }
    if let Some(extra) = t.next()? {
        return Err(DemError::Ascii(format!(
            "more than the {n} heights of {nc} × {nr} posts (next: `{extra}`)"
        )));
    }
    Ok(DemGrid {
        ncols: nc as u32,
        nrows: nr as u32,
        x_first,
        y_first,
        dx: sx,
        dy: sy,
        z,
        nodata,
        crs: DemCrs::Unstated,
        format: "ESRI ASCII grid".into(),
    })
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    const SMALL: &str = "ncols 3\nNROWS 2\nxllcorner 1000\nyllcorner 2000.5\ncellsize 10\n\
                         NODATA_value -9999\n1 2 3\n4 -9999 6.5\n";

    #[test]
    fn parses_a_small_grid_north_row_first() {
        let g = parse_ascii_grid(SMALL.as_bytes()).unwrap();
        assert_eq!((g.ncols, g.nrows, g.dx, g.dy), (3, 2, 10.0, 10.0));
        // Corner registration: post centres half a cell in.
        assert_eq!((g.x_first, g.y_first), (1005.0, 2015.5));
        assert_eq!(g.post(0, 0), 1.0);
        assert_eq!(g.post(2, 0), 3.0);
        assert_eq!(g.post(0, 1), 4.0);
        assert!(g.post(1, 1).is_nan());
        assert_eq!(g.post(2, 1), 6.5);
        assert_eq!(g.nodata_posts(), 1);
        assert_eq!(g.area_bounds(), [1000.0, 2000.5, 1030.0, 2020.5]);
        assert_eq!(g.crs, DemCrs::Unstated);
        // Centre registration, values spread over lines arbitrarily.
        let c = "ncols 2\nnrows 2\nxllcenter 5\nyllcenter 7\ncellsize 2\n1\n2 3\n4";
        let g = parse_ascii_grid(c.as_bytes()).unwrap();
        assert_eq!((g.x_first, g.y_first), (5.0, 9.0));
        assert_eq!(g.z, vec![1.0, 2.0, 3.0, 4.0]);
    }

    #[test]
    fn malformed_grids_are_refused_with_a_reason() {
        for (text, needle) in [
            ("", "ends inside the header"),
            (
                "ncols 2\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize 1\n1\n",
                "ends after 1 of 2",
            ),
            (
                "ncols 2\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2 3\n",
                "more than",
            ),
            (
                "ncols 2\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 x\n",
                "column 1",
            ),
            (
                "ncols 2\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize -1\n1 2\n",
                "spacing",
            ),
            (
                "ncols 2.5\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2\n",
                "count",
            ),
            (
                "ncols 2\nnrows 1\nyllcorner 0\ncellsize 1\n1 2\n",
                "xllcorner",
            ),
            (
                "ncols 2\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize 1\nfoo 3\n1 2\n",
                "unknown",
            ),
            (
                "ncols 2\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 -3.4e38\n",
                "NODATA",
            ),
            (
                "ncols 100000\nnrows 100000\nxllcorner 0\nyllcorner 0\ncellsize 1\n1\n",
                "limit",
            ),
            (
                "ncols 0\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize 1\n5\n",
                "empty",
            ),
        ] {
            let e = parse_ascii_grid(text.as_bytes()).unwrap_err().to_string();
            assert!(e.contains(needle), "{text:?}: {e}");
        }
        let long = format!("ncols {}\n", "9".repeat(100));
        assert!(parse_ascii_grid(long.as_bytes())
            .unwrap_err()
            .to_string()
            .contains("longer"));
    }
}
