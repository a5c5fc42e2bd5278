//! Output formats shared by the subcommands.

use std::fs::File;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

use comfy_table::{presets, CellAlignment, Table};

/// How a subcommand prints its result.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Format {
    /// Aligned text for a terminal.
    #[default]
    Table,
    /// Comma-separated values with a header row.
    Csv,
    /// One JSON object.
    Json,
}

/// A plain aligned text table: first column left, the others right.
pub fn text_table(header: &[&str], rows: &[Vec<String>]) -> String {
    let mut table = Table::new();
    table.load_preset(presets::NOTHING);
    table.set_header(header.to_vec());
    for row in rows {
        table.add_row(row.clone());
    }
    for (i, column) in table.column_iter_mut().enumerate() {
        column.set_cell_alignment(if i == 0 {
            CellAlignment::Left
        } else {
            CellAlignment::Right
        });
    }
    let mut text = table.trim_fmt();
    text.push('\n');
    text
}

/// CSV text with a header row.
pub fn csv_text(header: &[&str], rows: &[Vec<String>]) -> anyhow::Result<String> {
    let mut writer = csv::Writer::from_writer(Vec::new());
    writer.write_record(header)?;
    for row in rows {
        writer.write_record(row)?;
    }
    Ok(String::from_utf8(writer.into_inner()?)?)
}

/// Pretty JSON text with a trailing newline.
pub fn json_text(value: &impl serde::Serialize) -> anyhow::Result<String> {
    let mut text = serde_json::to_string_pretty(value)?;
    text.push('\n');
    Ok(text)
}

/// Formats a number with `decimals` digits after the point.
pub fn fixed(value: f64, decimals: usize) -> String {
    format!("{value:.decimals$}")
}

/// Formats a number for CSV with full round-trip precision.
pub fn exact(value: f64) -> String {
    value.to_string()
}

/// Name prefix of our temporary files: a file left by a killed run is
/// recognisably ours (see [`remove_stray_temp_files`]).
pub const TEMP_PREFIX: &str = ".pevsize-tmp-";

/// A temporary file in `dir`, named `TEMP_PREFIX…`, removed when dropped.
/// New files get the usual mode 0666 less the umask.
pub fn temp_file_in(dir: &Path) -> io::Result<tempfile::NamedTempFile> {
    let mut builder = tempfile::Builder::new();
    builder.prefix(TEMP_PREFIX);
    #[cfg(unix)]
    builder.permissions(std::os::unix::fs::PermissionsExt::from_mode(0o666));
    builder.tempfile_in(dir)
}

/// Removes the temporary files of ours that a killed run (`kill -9`) left
/// in `dir`. Two runs into one folder at once are not supported.
pub fn remove_stray_temp_files(dir: &Path) -> io::Result<()> {
    for entry in std::fs::read_dir(dir)? {
        let entry = entry?;
        let ours = entry.file_name().to_string_lossy().starts_with(TEMP_PREFIX);
        if ours && entry.file_type()?.is_file() {
            std::fs::remove_file(entry.path())?;
        }
    }
    Ok(())
}

/// Writes `bytes` to `path` as one [`OutputFile`].
pub fn write_atomically(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let mut file = OutputFile::create(path)?;
    file.write_all(bytes)?;
    file.commit()
}

/// An output file being written. A regular file (or a new one) is written
/// to a temporary file in its folder and renamed over it by
/// [`commit`](Self::commit), so that no half-written file is ever left at
/// its path; a symlink is followed and its target replaced, not the link.
/// Anything else (`/dev/stdout`, `/dev/null`, a named pipe) is written
/// directly. New files get the usual mode 0666 less the umask.
pub struct OutputFile {
    path: PathBuf,
    sink: Sink,
}

enum Sink {
    Temporary(tempfile::NamedTempFile),
    Direct(File),
}

impl OutputFile {
    /// Opens the output `path` for writing.
    pub fn create(path: &Path) -> io::Result<Self> {
        match std::fs::metadata(path) {
            Ok(meta) if !meta.is_file() => {
                let file = std::fs::OpenOptions::new()
                    .write(true)
                    .truncate(true)
                    .open(path)?;
                return Ok(OutputFile {
                    path: path.to_path_buf(),
                    sink: Sink::Direct(file),
                });
            }
            Err(e) if e.kind() != io::ErrorKind::NotFound => return Err(e),
            _ => {}
        }
        let path = symlink_target(path)?;
        let dir = path
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        let temp = temp_file_in(dir)?;
        Ok(OutputFile {
            path,
            sink: Sink::Temporary(temp),
        })
    }

    /// Puts the written file in place.
    pub fn commit(self) -> io::Result<()> {
        match self.sink {
            Sink::Temporary(mut temp) => {
                temp.flush()?;
                temp.persist(&self.path).map_err(|e| e.error)?;
                Ok(())
            }
            Sink::Direct(mut file) => file.flush(),
        }
    }
}

impl Write for OutputFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        match &mut self.sink {
            Sink::Temporary(temp) => temp.write(buf),
            Sink::Direct(file) => file.write(buf),
        }
    }

    fn flush(&mut self) -> io::Result<()> {
        match &mut self.sink {
            Sink::Temporary(temp) => temp.flush(),
            Sink::Direct(file) => file.flush(),
        }
    }
}

/// The file a chain of symlinks at `path` ends at (`path` itself when it
/// is no symlink); the target may not exist yet.
fn symlink_target(path: &Path) -> io::Result<PathBuf> {
    const MAX_LINKS: usize = 40;
    let mut path = path.to_path_buf();
    for _ in 0..MAX_LINKS {
        match std::fs::symlink_metadata(&path) {
            Ok(meta) if meta.file_type().is_symlink() => {
                let target = std::fs::read_link(&path)?;
                path = path.parent().unwrap_or(Path::new("")).join(target);
            }
            _ => return Ok(path),
        }
    }
    Err(io::Error::other("too many levels of symbolic links"))
}
