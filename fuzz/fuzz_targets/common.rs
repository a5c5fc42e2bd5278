//! Shared by the fuzz targets: the property every reader must keep.

/// Panics when `result` is an error whose cause chain (as the CLI prints
/// it, `a: b: c`) spans more than one line.
pub fn assert_one_line<T>(result: Result<T, pevsize::Error>) {
    let Err(error) = result else {
        return;
    };
    let mut message = error.to_string();
    let mut source = std::error::Error::source(&error);
    while let Some(e) = source {
        message.push_str(": ");
        message.push_str(&e.to_string());
        source = e.source();
    }
    assert!(!message.contains('\n'), "error on several lines: {message}");
}
