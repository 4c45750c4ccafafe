//! The library's error type: every failure a user can cause names the file, and where it helps the
//! line, and says what was expected.

use std::path::PathBuf;

/// Everything that can go wrong in simgrasp's library.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file or folder the user named could not be read (missing, unreadable): bad input.
    #[error("{}: {cause}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// What the operating system said.
        cause: std::io::Error,
    },
    /// A file or folder could not be written (a full disk, no permission): not the input's fault.
    #[error("{}: could not write: {cause}", path.display())]
    Write {
        /// The file or folder.
        path: PathBuf,
        /// What the operating system said.
        cause: std::io::Error,
    },
    /// Something could not be serialised (a bug, not bad input).
    #[error("serialising {what}: {message}")]
    Serialise {
        /// What was being written.
        what: String,
        /// The serialiser's message.
        message: String,
    },
    /// A text file has a line that is not what its format expects.
    #[error("{}:{line}: {message}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What was expected and what was found.
        message: String,
    },
    /// A structured file (a scene) does not parse at a line and column.
    #[error("{}:{line}:{column}: {message}", path.display())]
    Syntax {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What the parser expected.
        message: String,
    },
    /// A field of a file parses but its value is not allowed.
    #[error("{}: {field}: {message}", path.display())]
    Field {
        /// The file.
        path: PathBuf,
        /// The field, as a path (`objects[1].mass_kg`).
        field: String,
        /// What is wrong and what was expected.
        message: String,
    },
    /// A robot description (URDF) cannot be used.
    #[error("{}: {message}", path.display())]
    Urdf {
        /// The URDF file.
        path: PathBuf,
        /// What is wrong and what was expected.
        message: String,
    },
    /// A mesh file cannot be read or used.
    #[error("{}: {message}", path.display())]
    Mesh {
        /// The mesh file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// An image could not be decoded or encoded.
    #[error("{}: {message}", path.display())]
    Image {
        /// The image file.
        path: PathBuf,
        /// What the decoder or encoder said.
        message: String,
    },
    /// A dataset folder is laid out in a way simgrasp cannot read.
    #[error("{}: {message}", path.display())]
    Dataset {
        /// The folder or file concerned.
        path: PathBuf,
        /// What is wrong and what was expected.
        message: String,
    },
    /// A depth image (or point cloud) holds no finite depth at all: nothing can be predicted from
    /// it. `cornell-eval` scores such an image as a miss with a warning; elsewhere it is bad input.
    #[error("{}: holds no finite depth value (every pixel NaN or infinite, or no point with finite x y z)", path.display())]
    NoDepth {
        /// The depth file.
        path: PathBuf,
    },
    /// A colour image and its depth image disagree in size.
    #[error(
        "{} is {rgb_width}x{rgb_height} but its depth image {} is {depth_width}x{depth_height}: they must be the same size",
        rgb_path.display(),
        depth_path.display()
    )]
    SizeMismatch {
        /// The colour image.
        rgb_path: PathBuf,
        /// Its width, pixels.
        rgb_width: u32,
        /// Its height, pixels.
        rgb_height: u32,
        /// The depth image.
        depth_path: PathBuf,
        /// Its width, pixels.
        depth_width: u32,
        /// Its height, pixels.
        depth_height: u32,
    },
    /// A setting given by the caller is out of range.
    #[error("{name}: {message}")]
    InvalidArgument {
        /// The setting (a flag or config field).
        name: String,
        /// What is wrong and what was expected.
        message: String,
    },
    /// A predictor could not produce grasps for an image.
    #[error("predictor {predictor}{}: {message}", on_image(image))]
    Predictor {
        /// The predictor's name.
        predictor: String,
        /// The image's id.
        image: String,
        /// What went wrong.
        message: String,
    },
    /// The renderer could not start or draw.
    #[error("render: {message}")]
    Render {
        /// What went wrong and, where it helps, what to install.
        message: String,
    },
    /// The machine could not give the run what it needs (worker threads): not the input's fault.
    #[error("{message}")]
    Resources {
        /// What could not be had, and why.
        message: String,
    },
    /// libtorch reported an error.
    #[cfg(feature = "torch")]
    #[error("libtorch: {0}")]
    Torch(#[from] tch::TchError),
}

/// ` on IMAGE`, or nothing when the error is not about one image.
fn on_image(image: &str) -> String {
    if image.is_empty() {
        String::new()
    } else {
        format!(" on {image}")
    }
}

impl Error {
    /// True when the error comes from what the user gave (files, flags): the CLI exits 2 for these.
    pub fn is_user_input(&self) -> bool {
        match self {
            Error::Io { .. }
            | Error::Parse { .. }
            | Error::Image { .. }
            | Error::Syntax { .. }
            | Error::Field { .. }
            | Error::Urdf { .. }
            | Error::Mesh { .. }
            | Error::Dataset { .. }
            | Error::NoDepth { .. }
            | Error::SizeMismatch { .. }
            | Error::InvalidArgument { .. } => true,
            Error::Predictor { .. }
            | Error::Render { .. }
            | Error::Write { .. }
            | Error::Resources { .. }
            | Error::Serialise { .. } => false,
            #[cfg(feature = "torch")]
            Error::Torch(_) => false,
        }
    }

    /// An `Io` error for `path`: reading it failed.
    pub fn io(path: impl Into<PathBuf>, cause: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            cause,
        }
    }

    /// A `Write` error for `path`.
    pub fn write(path: impl Into<PathBuf>, cause: std::io::Error) -> Self {
        Error::Write {
            path: path.into(),
            cause,
        }
    }

    /// A `Serialise` error for `what`.
    pub fn serialise(what: impl Into<String>, message: impl std::fmt::Display) -> Self {
        Error::Serialise {
            what: what.into(),
            message: message.to_string(),
        }
    }

    /// A `Parse` error at `line` (1-based) of `path`.
    pub fn parse(path: impl Into<PathBuf>, line: usize, message: impl Into<String>) -> Self {
        Error::Parse {
            path: path.into(),
            line,
            message: message.into(),
        }
    }

    /// A `Dataset` error about `path`.
    pub fn dataset(path: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        Error::Dataset {
            path: path.into(),
            message: message.into(),
        }
    }

    /// A `Field` error for `field` of `path`.
    pub fn field(
        path: impl Into<PathBuf>,
        field: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        Error::Field {
            path: path.into(),
            field: field.into(),
            message: message.into(),
        }
    }

    /// An `InvalidArgument` error for the setting `name`.
    pub fn invalid(name: impl Into<String>, message: impl Into<String>) -> Self {
        Error::InvalidArgument {
            name: name.into(),
            message: message.into(),
        }
    }
}

/// The library's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
