//! NumPy files: `.npy` (one array) and `.npz` (several, a zip of `.npy` files, stored
//! uncompressed), float64 or uint32, as `np.load` reads them. Written atomically.

use std::io::Write as _;
use std::path::Path;

use anyhow::{Context, Result};
use npyz::WriterBuilder;

use super::{write_atomic, AtomicFile};

/// The values of an array.
#[derive(Clone, Copy)]
pub enum Data<'a> {
    F64(&'a [f64]),
    U32(&'a [u32]),
}

impl Data<'_> {
    fn len(&self) -> usize {
        match self {
            Data::F64(d) => d.len(),
            Data::U32(d) => d.len(),
        }
    }
}

/// An array to write: `shape` (row-major dims), `data` in C order, or in Fortran
/// (column-major) order when `fortran` is set.
pub struct Array<'a> {
    pub name: &'a str,
    pub shape: Vec<u64>,
    pub data: Data<'a>,
    pub fortran: bool,
}

impl<'a> Array<'a> {
    /// A one-dimensional array.
    pub fn vector(name: &'a str, data: Data<'a>) -> Array<'a> {
        Array {
            name,
            shape: vec![data.len() as u64],
            data,
            fortran: false,
        }
    }
}

fn write_values<T: npyz::AutoSerialize + Copy>(
    buf: &mut Vec<u8>,
    a: &Array,
    data: &[T],
) -> Result<()> {
    let order = if a.fortran {
        npyz::Order::Fortran
    } else {
        npyz::Order::C
    };
    let mut w = npyz::WriteOptions::<T>::new()
        .default_dtype()
        .shape(&a.shape)
        .order(order)
        .writer(buf)
        .begin_nd()?;
    w.extend(data.iter().copied())?;
    w.finish()?;
    Ok(())
}

/// The `.npy` bytes of one array.
pub fn npy_bytes(a: &Array) -> Result<Vec<u8>> {
    let expected: u64 = a.shape.iter().product();
    anyhow::ensure!(
        expected == a.data.len() as u64,
        "array '{}': shape {:?} holds {expected} values, got {}",
        a.name,
        a.shape,
        a.data.len()
    );
    let mut buf = Vec::with_capacity(a.data.len() * 8 + 128);
    match a.data {
        Data::F64(d) => write_values(&mut buf, a, d)?,
        Data::U32(d) => write_values(&mut buf, a, d)?,
    }
    Ok(buf)
}

/// Writes one array as `.npy`.
pub fn write_npy(path: &Path, a: &Array) -> Result<()> {
    write_atomic(path, &npy_bytes(a)?)
}

/// Writes a float64 `.npy` array of `shape` in C order whose values `fill` passes, in
/// order and in pieces of any length, to the sink it is given (a distance field at a time:
/// the whole array is never in memory). Atomic: nothing is at `path` unless every value came.
pub fn write_npy_streamed(
    path: &Path,
    shape: &[u64],
    fill: impl FnOnce(&mut dyn FnMut(&[f64]) -> Result<()>) -> Result<()>,
) -> Result<()> {
    let expected: u64 = shape.iter().product();
    let mut file = AtomicFile::create(path)?;
    npyz::WriteOptions::new_header_only()
        .dtype(<f64 as npyz::AutoSerialize>::default_dtype())
        .shape(shape)
        .writer(&mut file)
        .write_header_only()
        .with_context(|| format!("cannot write {}", path.display()))?;
    let mut written = 0u64;
    let mut bytes = Vec::with_capacity(8 * 4096);
    fill(&mut |values: &[f64]| {
        written += values.len() as u64;
        anyhow::ensure!(
            written <= expected,
            "{}: more values than its shape holds ({expected})",
            path.display()
        );
        for chunk in values.chunks(4096) {
            bytes.clear();
            bytes.extend(chunk.iter().flat_map(|v| v.to_le_bytes()));
            file.write_all(&bytes)
                .with_context(|| format!("cannot write {}", path.display()))?;
        }
        Ok(())
    })?;
    anyhow::ensure!(
        written == expected,
        "{}: {written} values given, its shape holds {expected}",
        path.display()
    );
    file.commit()
}

/// Writes arrays as `.npz` (`np.load(path)[name]`).
pub fn write_npz(path: &Path, arrays: &[Array]) -> Result<()> {
    write_atomic(path, &npz_bytes(arrays)?)
}

/// The `.npz` bytes of arrays (deterministic: fixed entry times, no compression).
pub fn npz_bytes(arrays: &[Array]) -> Result<Vec<u8>> {
    let mut zip = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Stored)
        .last_modified_time(zip::DateTime::default())
        .large_file(true);
    for a in arrays {
        zip.start_file(format!("{}.npy", a.name), opts)
            .context("npz entry")?;
        zip.write_all(&npy_bytes(a)?)?;
    }
    Ok(zip.finish().context("npz")?.into_inner())
}

/// One array read back from an `.npz`: shape, order and values.
pub struct ReadArray<T> {
    pub shape: Vec<u64>,
    pub fortran: bool,
    pub data: Vec<T>,
}

/// Reads the `.npz` file's bytes and returns its array `name` (without `.npy`).
pub fn npz_array<T: npyz::Deserialize>(
    zip: &mut zip::ZipArchive<std::io::Cursor<&[u8]>>,
    name: &str,
) -> Result<ReadArray<T>> {
    let mut entry = zip
        .by_name(&format!("{name}.npy"))
        .with_context(|| format!("no array '{name}'"))?;
    let mut bytes = Vec::with_capacity(entry.size() as usize);
    std::io::Read::read_to_end(&mut entry, &mut bytes)?;
    let npy = npyz::NpyFile::new(&bytes[..]).with_context(|| format!("array '{name}'"))?;
    let shape = npy.shape().to_vec();
    let fortran = npy.order() == npyz::Order::Fortran;
    let data = npy
        .into_vec::<T>()
        .with_context(|| format!("array '{name}': wrong type"))?;
    Ok(ReadArray {
        shape,
        fortran,
        data,
    })
}

/// Opens `.npz` bytes for [`npz_array`].
pub fn open_npz(bytes: &[u8]) -> Result<zip::ZipArchive<std::io::Cursor<&[u8]>>> {
    zip::ZipArchive::new(std::io::Cursor::new(bytes)).context("not an .npz (zip) file")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_streamed_npy_has_the_bytes_of_the_whole_array_and_nothing_when_short() {
        let dir = tempfile::tempdir().unwrap();
        let values = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        let path = dir.path().join("s.npy");
        write_npy_streamed(&path, &[2, 3], |sink| {
            sink(&values[..1])?;
            sink(&values[1..])
        })
        .unwrap();
        let whole = npy_bytes(&Array {
            name: "x",
            shape: vec![2, 3],
            data: Data::F64(&values),
            fortran: false,
        })
        .unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), whole);
        let short = write_npy_streamed(&dir.path().join("short.npy"), &[2, 3], |sink| {
            sink(&values[..5])
        });
        assert!(short.unwrap_err().to_string().contains("5 values given"));
        let long = write_npy_streamed(&dir.path().join("long.npy"), &[2], |sink| sink(&values));
        assert!(long.unwrap_err().to_string().contains("more values"));
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            1,
            "only s.npy"
        );
    }

    #[test]
    fn npy_header_and_values() {
        let a = Array {
            name: "x",
            shape: vec![2, 3],
            data: Data::F64(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]),
            fortran: true,
        };
        let b = npy_bytes(&a).unwrap();
        assert!(b.starts_with(b"\x93NUMPY"));
        let header = String::from_utf8_lossy(&b[10..80]);
        assert!(
            header.contains("'fortran_order': True") && header.contains("(2, 3, )"),
            "{header}"
        );
        let read = npyz::NpyFile::new(&b[..]).unwrap();
        assert_eq!(
            read.into_vec::<f64>().unwrap(),
            [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
        );
        let u = npy_bytes(&Array::vector("u", Data::U32(&[7, 8]))).unwrap();
        let read = npyz::NpyFile::new(&u[..]).unwrap();
        assert_eq!(read.into_vec::<u32>().unwrap(), [7, 8]);
        assert!(npy_bytes(&Array {
            shape: vec![4],
            ..a
        })
        .is_err());
    }
}
