//! GeoTIFF elevation rasters (the `tiff` crate): one band of int8/16/32/64,
//! uint8/16/32/64, float32 or float64 samples, in strips or tiles, any of the
//! crate's compressions; georeferenced by `ModelPixelScaleTag` (33550) and one
//! `ModelTiepointTag` (33922); the CRS from `GeoKeyDirectoryTag` (34735); NODATA
//! from `GDAL_NODATA` (42113, text). Pure: parses from any `Read + Seek`; the
//! size is checked against [`MAX_POSTS`] before the raster is decoded.

use super::grid::{check_georef, check_size, DemCrs, DemGrid, MAX_POSTS};
use super::DemError;
use crate::survey::units::{
    geographic_epsg, geokeys, units_from_geokeys, vertical_epsg_unit, LengthUnit, UnitsFound,
};
use std::io::{Read, Seek};
use tiff::decoder::{ChunkType, Decoder, DecodingResult, Limits};
use tiff::tags::Tag;
use tiff::ColorType;

/// Tag of GDAL's NODATA text.
const GDAL_NODATA: u16 = 42113;
/// `ModelTransformationTag` (an affine matrix instead of scale + tiepoint).
const MODEL_TRANSFORMATION: u16 = 34264;
/// Most GeoKey entries read.
const MAX_GEOKEYS: usize = 256;

fn tiff_err(e: tiff::TiffError) -> DemError {
    DemError::Tiff(e.to_string())
}

/// The (key, short value) GeoKeys stored in the directory itself (location 0).
pub fn parse_geokey_directory(dir: &[u16]) -> Result<Vec<(u16, u16)>, DemError> {
    let [_, _, _, n, rest @ ..] = dir else {
        return Err(DemError::Tiff(format!(
            "GeoKeyDirectoryTag has {} values, fewer than its 4-value header",
            dir.len()
        )));
    };
    let n = usize::from(*n);
    if n > MAX_GEOKEYS || rest.len() < 4 * n {
        return Err(DemError::Tiff(format!(
            "GeoKeyDirectoryTag declares {n} keys but holds {} values",
            rest.len()
        )));
    }
    Ok(rest
        .chunks_exact(4)
        .take(n)
        .filter(|e| e[1] == 0 && e[2] == 1)
        .map(|e| (e[0], e[3]))
        .collect())
}

/// The `GeoKeyDirectoryTag` values of `keys` (key, short value) stored in the
/// directory itself: the inverse of [`parse_geokey_directory`] (LAS files carry
/// the same directory in their GeoTIFF VLR).
pub fn geokey_directory(keys: &[(u16, u16)]) -> Vec<u16> {
    let mut dir = vec![1u16, 1, 0, keys.len() as u16];
    for &(k, v) in keys {
        dir.extend_from_slice(&[k, 0, 1, v]);
    }
    dir
}

/// Writes a one-band GeoTIFF of `values` (row 0 north, `w × h` samples of the
/// colour type `C`) in strips of `rows_per_strip` rows, georeferenced by
/// `ModelPixelScaleTag` `scale` and `ModelTiepointTag` `tie`, with the GeoKeys
/// `keys` (none if empty) and the GDAL NODATA text `nodata`; for tests, seeds
/// and tools (the reader is [`parse_geotiff`]).
#[allow(clippy::too_many_arguments)] // one argument per tag of the file
pub fn write_geotiff<C: tiff::encoder::colortype::ColorType>(
    w: u32,
    h: u32,
    values: &[C::Inner],
    scale: [f64; 3],
    tie: [f64; 6],
    keys: &[(u16, u16)],
    nodata: Option<&str>,
    rows_per_strip: u32,
) -> Result<Vec<u8>, DemError>
where
    [C::Inner]: tiff::encoder::TiffValue,
{
    let mut buf = std::io::Cursor::new(Vec::new());
    {
        let mut enc = tiff::encoder::TiffEncoder::new(&mut buf).map_err(tiff_err)?;
        let mut img = enc.new_image::<C>(w, h).map_err(tiff_err)?;
        img.rows_per_strip(rows_per_strip).map_err(tiff_err)?;
        let e = img.encoder();
        e.write_tag(Tag::ModelPixelScaleTag, &scale[..])
            .map_err(tiff_err)?;
        e.write_tag(Tag::ModelTiepointTag, &tie[..])
            .map_err(tiff_err)?;
        if !keys.is_empty() {
            e.write_tag(Tag::GeoKeyDirectoryTag, &geokey_directory(keys)[..])
                .map_err(tiff_err)?;
        }
        if let Some(n) = nodata {
            e.write_tag(Tag::Unknown(GDAL_NODATA), n)
                .map_err(tiff_err)?;
        }
        img.write_data(values).map_err(tiff_err)?;
    }
    Ok(buf.into_inner())
}

/// The CRS GeoKeys state.
pub fn crs_from_geokeys(keys: &[(u16, u16)]) -> Result<DemCrs, DemError> {
    let get = |id: u16| keys.iter().find(|k| k.0 == id).map(|k| k.1);
    match units_from_geokeys(keys) {
        UnitsFound::Units(units) => {
            let source = match get(geokeys::PROJECTED_CS_TYPE) {
                Some(c) if c != geokeys::USER_DEFINED => format!("GeoTIFF keys, EPSG {c}"),
                _ => "GeoTIFF keys".into(),
            };
            Ok(DemCrs::Projected { units, source })
        }
        UnitsFound::Geographic => {
            let angular = get(geokeys::GEOG_ANGULAR_UNITS).unwrap_or(9102);
            if angular != 9102 {
                return Err(DemError::Crs(format!(
                    "geographic CRS with GeogAngularUnitsGeoKey {angular}: only degrees (9102) \
                     are supported"
                )));
            }
            let code = get(geokeys::GEOGRAPHIC_TYPE);
            let name = match code {
                Some(c) if geographic_epsg(u32::from(c)) => format!("EPSG {c}"),
                Some(geokeys::USER_DEFINED) | None => "user-defined, read as WGS 84".into(),
                Some(c) => format!("EPSG {c}, read as WGS 84"),
            };
            let vertical = match (get(geokeys::VERTICAL_UNITS), get(geokeys::VERTICAL_CS_TYPE)) {
                (Some(v), _) => LengthUnit::from_epsg(v).ok_or_else(|| {
                    DemError::Crs(format!(
                        "VerticalUnitsGeoKey {v} is not metre (9001), foot (9002) or US survey \
                         foot (9003)"
                    ))
                })?,
                (None, Some(c)) => {
                    vertical_epsg_unit(u32::from(c)).unwrap_or_else(LengthUnit::metre)
                }
                (None, None) => LengthUnit::metre(),
            };
            Ok(DemCrs::Geographic { name, vertical })
        }
        UnitsFound::Undetermined(why) => Err(DemError::Crs(why)),
    }
}

fn nodata_of(text: &str) -> Result<f64, DemError> {
    let t = text.trim_matches(|c: char| c == '\0' || c.is_whitespace());
    match t.to_ascii_lowercase().as_str() {
        "nan" | "-nan" => Ok(f64::NAN),
        _ => t
            .parse::<f64>()
            .map_err(|_| DemError::Tiff(format!("GDAL_NODATA `{t}` is not a number"))),
    }
}

fn samples_to_f32(
    r: DecodingResult,
    nodata: Option<f64>,
    ncols: u64,
) -> Result<Vec<f32>, DemError> {
    fn conv<T: Copy + Into<f64>>(
        v: Vec<T>,
        nodata: Option<f64>,
        ncols: u64,
    ) -> Result<Vec<f32>, DemError> {
        let mut out = Vec::with_capacity(v.len());
        for (k, x) in v.into_iter().enumerate() {
            let x: f64 = x.into();
            let is_nodata = x.is_nan()
                || nodata.is_some_and(|d| x == d || (x as f32) == (d as f32) && d.is_finite());
            if is_nodata {
                out.push(f32::NAN);
            } else if !x.is_finite() || x.abs() > super::MAX_HEIGHT {
                let k = k as u64;
                return Err(DemError::Tiff(format!(
                    "row {}, column {}: height {x} is beyond ±{} (an undeclared NODATA value?)",
                    k / ncols,
                    k % ncols,
                    super::MAX_HEIGHT
                )));
            } else {
                out.push(x as f32);
            }
        }
        Ok(out)
    }
    match r {
        DecodingResult::I8(v) => conv(v, nodata, ncols),
        DecodingResult::I16(v) => conv(v, nodata, ncols),
        DecodingResult::I32(v) => conv(v, nodata, ncols),
        DecodingResult::U8(v) => conv(v, nodata, ncols),
        DecodingResult::U16(v) => conv(v, nodata, ncols),
        DecodingResult::U32(v) => conv(v, nodata, ncols),
        DecodingResult::F32(v) => conv(v, nodata, ncols),
        DecodingResult::F64(v) => conv(v, nodata, ncols),
        // 64-bit integers: exact to 2^53, far beyond any height.
        DecodingResult::I64(v) => conv(v.into_iter().map(|x| x as f64).collect(), nodata, ncols),
        DecodingResult::U64(v) => conv(v.into_iter().map(|x| x as f64).collect(), nodata, ncols),
        DecodingResult::F16(v) => conv(v.into_iter().map(f64::from).collect(), nodata, ncols),
    }
}

/// Parses a GeoTIFF elevation raster (the first image of the file).
pub fn parse_geotiff<R: Read + Seek>(reader: R) -> Result<DemGrid, DemError> {
    let mut limits = Limits::default();
    limits.decoding_buffer_size = (MAX_POSTS * 8) as usize;
    let mut d = Decoder::new(reader).map_err(tiff_err)?.with_limits(limits);
    let (w, h) = d.dimensions().map_err(tiff_err)?;
    check_size(u64::from(w), u64::from(h)).map_err(DemError::Tiff)?;
    let color = d.colortype().map_err(tiff_err)?;
    let bits = match color {
        ColorType::Gray(b) => b,
        other => {
            return Err(DemError::Tiff(format!(
                "{other:?} image: an elevation raster has one band (gray)"
            )))
        }
    };
    if d.find_tag(Tag::Unknown(MODEL_TRANSFORMATION))
        .map_err(tiff_err)?
        .is_some()
    {
        return Err(DemError::Tiff(
            "georeferenced by ModelTransformationTag (34264): only ModelPixelScaleTag + \
             ModelTiepointTag are supported"
                .into(),
        ));
    }
    let scale = d
        .find_tag(Tag::ModelPixelScaleTag)
        .map_err(tiff_err)?
        .ok_or_else(|| DemError::Tiff("no ModelPixelScaleTag (33550): not georeferenced".into()))?
        .into_f64_vec()
        .map_err(tiff_err)?;
    let tie = d
        .find_tag(Tag::ModelTiepointTag)
        .map_err(tiff_err)?
        .ok_or_else(|| DemError::Tiff("no ModelTiepointTag (33922): not georeferenced".into()))?
        .into_f64_vec()
        .map_err(tiff_err)?;
    let (&[sx, sy, ..], &[ti, tj, _, tx, ty, ..]) = (&scale[..], &tie[..]) else {
        return Err(DemError::Tiff(format!(
            "ModelPixelScaleTag has {} values (3 expected), ModelTiepointTag {} (6 expected)",
            scale.len(),
            tie.len()
        )));
    };
    if tie.len() > 6 {
        return Err(DemError::Tiff(format!(
            "{} tiepoints: only one tiepoint with a pixel scale is supported",
            tie.len() / 6
        )));
    }
    let keys = match d.find_tag(Tag::GeoKeyDirectoryTag).map_err(tiff_err)? {
        Some(v) => parse_geokey_directory(&v.into_u16_vec().map_err(tiff_err)?)?,
        None => Vec::new(),
    };
    let crs = if keys.is_empty() {
        DemCrs::Unstated
    } else {
        crs_from_geokeys(&keys)?
    };
    // Pixel is area (default): the tiepoint's raster point (i, j) is a corner and
    // pixel (c, r)'s centre is raster (c + ½, r + ½); pixel is point: (c, r).
    let point = keys
        .iter()
        .any(|&(k, v)| k == geokeys::RASTER_TYPE && v == 2);
    let half = if point { 0.0 } else { 0.5 };
    let x_first = tx + (half - ti) * sx;
    let y_first = ty - (half - tj) * sy;
    check_georef(x_first, y_first, sx, sy).map_err(|e| {
        DemError::Tiff(format!(
            "{e} (ModelPixelScaleTag {sx}, {sy}: a north-up raster has both positive)"
        ))
    })?;
    let nodata = match d.find_tag(Tag::Unknown(GDAL_NODATA)).map_err(tiff_err)? {
        Some(v) => Some(nodata_of(&v.into_string().map_err(tiff_err)?)?),
        None => None,
    };
    let layout = match d.get_chunk_type() {
        ChunkType::Strip => "strips",
        ChunkType::Tile => "tiles",
    };
    let raster = d.read_image().map_err(tiff_err)?;
    let kind = match &raster {
        DecodingResult::I8(_) => "int8",
        DecodingResult::I16(_) => "int16",
        DecodingResult::I32(_) => "int32",
        DecodingResult::I64(_) => "int64",
        DecodingResult::U8(_) => "uint8",
        DecodingResult::U16(_) => "uint16",
        DecodingResult::U32(_) => "uint32",
        DecodingResult::U64(_) => "uint64",
        DecodingResult::F16(_) => "float16",
        DecodingResult::F32(_) => "float32",
        DecodingResult::F64(_) => "float64",
    };
    let z = samples_to_f32(raster, nodata, u64::from(w))?;
    if z.len() as u64 != u64::from(w) * u64::from(h) {
        return Err(DemError::Tiff(format!(
            "decoded {} samples for {w} × {h} posts",
            z.len()
        )));
    }
    Ok(DemGrid {
        ncols: w,
        nrows: h,
        x_first,
        y_first,
        dx: sx,
        dy: sy,
        z,
        nodata,
        crs,
        format: format!("GeoTIFF {kind} ({bits}-bit), {layout}"),
    })
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use std::io::Cursor;
    use tiff::encoder::colortype;

    #[test]
    fn int16_geographic_with_nodata() {
        // 3 × 2 posts of 3 arc-seconds from (-97.5, 32.8), pixel is area.
        let s = 3.0 / 3600.0;
        let bytes = write_geotiff::<colortype::GrayI16>(
            3,
            2,
            &[100, 101, 102, -32768, 104, 105],
            [s, s, 0.0],
            [0.0, 0.0, 0.0, -97.5, 32.8, 0.0],
            &[(1024, 2), (1025, 1), (2048, 4326), (2054, 9102)],
            Some("-32768"),
            1,
        )
        .unwrap();
        let g = parse_geotiff(Cursor::new(bytes)).unwrap();
        assert_eq!((g.ncols, g.nrows), (3, 2));
        assert!((g.x_first - (-97.5 + s / 2.0)).abs() < 1e-12);
        assert!((g.y_first - (32.8 - s / 2.0)).abs() < 1e-12);
        assert_eq!(g.post(1, 0), 101.0);
        assert!(g.post(0, 1).is_nan());
        assert_eq!(g.post(2, 1), 105.0);
        assert_eq!(g.nodata, Some(-32768.0));
        assert!(matches!(&g.crs, DemCrs::Geographic { name, .. } if name == "EPSG 4326"));
        assert!(g.format.contains("int16"), "{}", g.format);
    }

    #[test]
    fn float_projected_point_registration_and_errors() {
        let v: Vec<f32> = (0..12).map(|k| 50.0 + k as f32 * 0.5).collect();
        let bytes = write_geotiff::<colortype::Gray32Float>(
            4,
            3,
            &v,
            [2.0, 2.0, 0.0],
            [0.0, 0.0, 0.0, 500_000.0, 4_000_000.0, 0.0],
            &[(1024, 1), (1025, 2), (3072, 32613)],
            None,
            2,
        )
        .unwrap();
        let g = parse_geotiff(Cursor::new(bytes)).unwrap();
        // Pixel is point: the tiepoint is the first post's centre.
        assert_eq!((g.x_first, g.y_first), (500_000.0, 4_000_000.0));
        assert_eq!(g.post(3, 2), 55.5);
        let DemCrs::Projected { units, source } = &g.crs else {
            panic!("{:?}", g.crs)
        };
        assert_eq!(units.horizontal.metres, 1.0);
        assert!(source.contains("32613"));
        // f64 and i32 samples.
        let bytes = write_geotiff::<colortype::Gray64Float>(
            2,
            1,
            &[1.25, f64::NAN],
            [1.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            &[(3072, 2154)],
            None,
            1,
        )
        .unwrap();
        let g = parse_geotiff(Cursor::new(bytes)).unwrap();
        assert_eq!(g.post(0, 0), 1.25);
        assert!(g.post(1, 0).is_nan());
        let bytes = write_geotiff::<colortype::GrayI32>(
            2,
            1,
            &[-5, 7],
            [1.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            &[(3072, 2154)],
            None,
            1,
        )
        .unwrap();
        assert_eq!(
            parse_geotiff(Cursor::new(bytes)).unwrap().z,
            vec![-5.0, 7.0]
        );
        // Undetermined units, south-up scale, a truncated file, not a TIFF.
        let bad_units = write_geotiff::<colortype::GrayI16>(
            1,
            1,
            &[1],
            [1.0, 1.0, 0.0],
            [0.0; 6],
            &[(1024, 1), (3072, 2263)],
            None,
            1,
        )
        .unwrap();
        let e = parse_geotiff(Cursor::new(bad_units))
            .unwrap_err()
            .to_string();
        assert!(e.contains("2263"), "{e}");
        let south_up = write_geotiff::<colortype::GrayI16>(
            1,
            1,
            &[1],
            [1.0, -1.0, 0.0],
            [0.0; 6],
            &[],
            None,
            1,
        )
        .unwrap();
        let e = parse_geotiff(Cursor::new(south_up))
            .unwrap_err()
            .to_string();
        assert!(e.contains("north-up"), "{e}");
        let good = write_geotiff::<colortype::GrayI16>(
            64,
            64,
            &[7; 64 * 64],
            [1.0, 1.0, 0.0],
            [0.0; 6],
            &[],
            None,
            8,
        )
        .unwrap();
        let e = parse_geotiff(Cursor::new(good[..good.len() / 2].to_vec()));
        assert!(e.is_err());
        assert!(parse_geotiff(Cursor::new(b"hello".to_vec())).is_err());
        // Dimensions patched to 60000 × 60000 in the IFD: refused from the header
        // (by the tiff crate's strip check or our post limit), before anything is
        // decoded or allocated.
        let mut huge = write_geotiff::<colortype::GrayI16>(
            1,
            1,
            &[1],
            [1.0, 1.0, 0.0],
            [0.0; 6],
            &[],
            None,
            1,
        )
        .unwrap();
        let ifd = u32::from_le_bytes(huge[4..8].try_into().unwrap()) as usize;
        let n = usize::from(u16::from_le_bytes([huge[ifd], huge[ifd + 1]]));
        let mut patched = 0;
        for k in 0..n {
            let e = ifd + 2 + 12 * k;
            let tag = u16::from_le_bytes([huge[e], huge[e + 1]]);
            let typ = u16::from_le_bytes([huge[e + 2], huge[e + 3]]);
            if tag == 256 || tag == 257 {
                match typ {
                    3 => huge[e + 8..e + 10].copy_from_slice(&60_000u16.to_le_bytes()),
                    _ => huge[e + 8..e + 12].copy_from_slice(&60_000u32.to_le_bytes()),
                }
                patched += 1;
            }
        }
        assert_eq!(patched, 2);
        let e = parse_geotiff(Cursor::new(huge)).unwrap_err().to_string();
        assert!(
            e.contains("limit") || e.contains("inconsistent sizes"),
            "{e}"
        );
        // A GeoKey directory shorter than it declares.
        assert!(parse_geokey_directory(&[1, 1, 0, 5, 1024, 0, 1, 1]).is_err());
    }
}
