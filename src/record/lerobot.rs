//! A [`Dataset`] on disk as LeRobot reads it (format v3.0): the frames in
//! `data/chunk-000/file-000.parquet`, one row an episode in
//! `meta/episodes/chunk-000/file-000.parquet`, the tasks in
//! `meta/tasks.parquet`, and `meta/info.json` and `meta/stats.json`.
//! Written into a folder beside the target and renamed into place, so a
//! dataset is all there or not there.

use super::dataset::{Dataset, Stats, QUANTILES};
use arrow_array::builder::{ListBuilder, StringBuilder};
use arrow_array::types::{Float64Type, Int64Type};
use arrow_array::{
    ArrayRef, FixedSizeListArray, Float32Array, Int64Array, ListArray, RecordBatch, StringArray,
};
use arrow_schema::{DataType, Field, Schema};
use serde_json::{json, Map, Value};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The format written.
pub const CODEBASE_VERSION: &str = "v3.0";

/// Files a chunk folder holds at most (LeRobot's).
const CHUNK_SIZE: usize = 1000;

/// A data file's size before the next episode starts another, megabytes
/// (LeRobot's).
const DATA_FILE_MB: usize = 100;

/// The frame columns LeRobot adds to every dataset, all `int64` but the
/// time.
const INDEX_COLUMNS: [&str; 4] = ["frame_index", "episode_index", "index", "task_index"];

/// Why a dataset was not written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LerobotError {
    /// The target is there and not an empty folder.
    #[error("{} exists and is not an empty folder; remove it or write to another (nothing was written)", .0.display())]
    Exists(PathBuf),
    /// A folder left by an export that did not finish.
    #[error("{} is left from an export that did not finish; remove it (nothing was written)", .0.display())]
    Partial(PathBuf),
    /// A file could not be written.
    #[error("{}: {error}", .path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// What went wrong.
        error: std::io::Error,
    },
    /// A table could not be made or written as Parquet.
    #[error("{}: {message}", .path.display())]
    Parquet {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
}

/// What was written.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Written {
    /// The files, relative to the dataset's folder.
    pub files: Vec<PathBuf>,
}

/// Writes `dataset` as the LeRobot dataset `dir` (which must not exist, or
/// be an empty folder), `robot_type` in its info if given.
pub fn write(
    dataset: &Dataset,
    dir: &Path,
    robot_type: Option<&str>,
) -> Result<Written, LerobotError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |error| LerobotError::Io { path, error }
    };
    let empty_dir = match std::fs::read_dir(dir) {
        Ok(entries) => {
            if entries.count() > 0 {
                return Err(LerobotError::Exists(dir.to_path_buf()));
            }
            true
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => false,
        // A file, or a folder that cannot be read.
        Err(e) if dir.is_dir() => return Err(io(dir)(e)),
        Err(_) => return Err(LerobotError::Exists(dir.to_path_buf())),
    };
    let partial = partial_dir(dir);
    if let Some(parent) = partial.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(io(parent))?;
    }
    match std::fs::create_dir(&partial) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
            return Err(LerobotError::Partial(partial))
        }
        Err(e) => return Err(io(&partial)(e)),
    }
    let files = match write_into(dataset, &partial, robot_type) {
        Ok(files) => files,
        Err(e) => {
            // Nothing half-written is left behind.
            let _ = std::fs::remove_dir_all(&partial);
            return Err(e);
        }
    };
    if empty_dir {
        std::fs::remove_dir(dir).map_err(io(dir))?;
    }
    std::fs::rename(&partial, dir).map_err(io(dir))?;
    Ok(Written { files })
}

/// The folder a dataset is written into before it is renamed to `dir`.
fn partial_dir(dir: &Path) -> PathBuf {
    let name = dir
        .file_name()
        .map_or_else(|| "dataset".into(), |n| n.to_string_lossy().into_owned());
    dir.with_file_name(format!(".{name}.partial"))
}

/// Where each episode's frames go: the data file, and its first frame's
/// global index.
struct Placement {
    chunk: usize,
    file: usize,
    from: usize,
}

/// Where each episode goes: data files in order, a new one once the next
/// episode would take one past `max_bytes` (an episode is never split), a
/// new chunk every [`CHUNK_SIZE`] files.
fn place(dataset: &Dataset, max_bytes: usize) -> Vec<Placement> {
    // Its vectors and time as float32, its four indices as int64.
    let frame_bytes = 4 * (dataset.state_names.len() + dataset.action_names.len() + 1) + 8 * 4;
    let mut placements = Vec::with_capacity(dataset.episodes.len());
    let (mut chunk, mut file, mut bytes, mut from) = (0, 0, 0, 0);
    for e in &dataset.episodes {
        if bytes > 0 && bytes + e.len() * frame_bytes > max_bytes {
            file += 1;
            if file == CHUNK_SIZE {
                chunk += 1;
                file = 0;
            }
            bytes = 0;
        }
        placements.push(Placement { chunk, file, from });
        bytes += e.len() * frame_bytes;
        from += e.len();
    }
    placements
}

fn write_into(
    dataset: &Dataset,
    root: &Path,
    robot_type: Option<&str>,
) -> Result<Vec<PathBuf>, LerobotError> {
    let mut files = Vec::new();
    let placements = place(dataset, DATA_FILE_MB << 20);
    let mut start = 0;
    while start < placements.len() {
        let (c, f) = (placements[start].chunk, placements[start].file);
        let end = placements[start..]
            .iter()
            .position(|p| (p.chunk, p.file) != (c, f))
            .map_or(placements.len(), |n| start + n);
        let rel = chunk_file("data", c, f);
        write_table(
            &root.join(&rel),
            data_table(dataset, start..end, &placements),
        )?;
        files.push(rel);
        start = end;
    }
    let rel = chunk_file("meta/episodes", 0, 0);
    write_table(&root.join(&rel), episodes_table(dataset, &placements))?;
    files.push(rel);
    let rel = PathBuf::from("meta/tasks.parquet");
    write_table(&root.join(&rel), tasks_table(dataset))?;
    files.push(rel);
    for (rel, value) in [
        ("meta/info.json", info(dataset, robot_type)),
        ("meta/stats.json", stats_json(&all_stats(dataset, None))),
    ] {
        let path = root.join(rel);
        let text = serde_json::to_string_pretty(&value).map_err(|e| LerobotError::Parquet {
            path: path.clone(),
            message: e.to_string(),
        })?;
        std::fs::write(&path, text + "\n").map_err(|error| LerobotError::Io { path, error })?;
        files.push(PathBuf::from(rel));
    }
    Ok(files)
}

/// `PREFIX/chunk-CCC/file-FFF.parquet`.
fn chunk_file(prefix: &str, chunk: usize, file: usize) -> PathBuf {
    PathBuf::from(format!("{prefix}/chunk-{chunk:03}/file-{file:03}.parquet"))
}

/// A table: its columns, and the schema's metadata.
struct Table {
    columns: Vec<(Field, ArrayRef)>,
    metadata: HashMap<String, String>,
}

impl Table {
    fn new() -> Table {
        Table {
            columns: Vec::new(),
            metadata: HashMap::new(),
        }
    }

    fn push(&mut self, name: &str, nullable: bool, array: ArrayRef) {
        self.columns
            .push((Field::new(name, array.data_type().clone(), nullable), array));
    }

    fn int64(&mut self, name: &str, values: impl IntoIterator<Item = usize>) {
        let values: Int64Array = values.into_iter().map(|v| v as i64).collect();
        self.push(name, false, Arc::new(values));
    }
}

fn write_table(path: &Path, table: Table) -> Result<(), LerobotError> {
    let parquet = |message: String| LerobotError::Parquet {
        path: path.to_path_buf(),
        message,
    };
    let (fields, arrays): (Vec<Field>, Vec<ArrayRef>) = table.columns.into_iter().unzip();
    let schema = Arc::new(Schema::new_with_metadata(fields, table.metadata));
    let batch = RecordBatch::try_new(schema.clone(), arrays).map_err(|e| parquet(e.to_string()))?;
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent).map_err(|error| LerobotError::Io {
            path: parent.to_path_buf(),
            error,
        })?;
    }
    let out = std::fs::File::create(path).map_err(|error| LerobotError::Io {
        path: path.to_path_buf(),
        error,
    })?;
    let props = parquet::file::properties::WriterProperties::builder()
        .set_compression(parquet::basic::Compression::SNAPPY)
        .build();
    let mut writer = parquet::arrow::ArrowWriter::try_new(out, schema, Some(props))
        .map_err(|e| parquet(e.to_string()))?;
    writer.write(&batch).map_err(|e| parquet(e.to_string()))?;
    let file = writer.into_inner().map_err(|e| parquet(e.to_string()))?;
    file.sync_all().map_err(|error| LerobotError::Io {
        path: path.to_path_buf(),
        error,
    })
}

/// Vectors of `width` as a fixed-size list column (a `Sequence` of that
/// length to Hugging Face's `datasets`).
fn vectors(rows: &[&[f32]], width: usize) -> ArrayRef {
    let values: Float32Array = rows.iter().flat_map(|r| r.iter().copied()).collect();
    let item = Arc::new(Field::new("item", DataType::Float32, true));
    Arc::new(FixedSizeListArray::new(
        item,
        i32::try_from(width).unwrap_or(i32::MAX),
        Arc::new(values),
        None,
    ))
}

/// The frames of episodes `range`.
fn data_table(dataset: &Dataset, range: std::ops::Range<usize>, placements: &[Placement]) -> Table {
    let episodes = &dataset.episodes[range.clone()];
    let state: Vec<&[f32]> = episodes
        .iter()
        .flat_map(|e| e.state_deg.iter().map(Vec::as_slice))
        .collect();
    let action: Vec<&[f32]> = episodes
        .iter()
        .flat_map(|e| e.action_deg.iter().map(Vec::as_slice))
        .collect();
    let mut t = Table::new();
    t.push(
        "observation.state",
        true,
        vectors(&state, dataset.state_names.len()),
    );
    t.push("action", true, vectors(&action, dataset.action_names.len()));
    let time: Float32Array = episodes
        .iter()
        .flat_map(|e| e.timestamp_s.iter().copied())
        .collect();
    t.push("timestamp", false, Arc::new(time));
    t.int64("frame_index", episodes.iter().flat_map(|e| 0..e.len()));
    t.int64(
        "episode_index",
        range
            .clone()
            .flat_map(|i| std::iter::repeat_n(i, dataset.episodes[i].len())),
    );
    t.int64(
        "index",
        range
            .clone()
            .flat_map(|i| placements[i].from..placements[i].from + dataset.episodes[i].len()),
    );
    t.int64(
        "task_index",
        episodes
            .iter()
            .flat_map(|e| std::iter::repeat_n(e.task_index, e.len())),
    );
    t
}

/// One row an episode: where its frames are, its task, its statistics.
fn episodes_table(dataset: &Dataset, placements: &[Placement]) -> Table {
    let n = dataset.episodes.len();
    let mut t = Table::new();
    t.int64("episode_index", 0..n);
    let mut tasks = ListBuilder::new(StringBuilder::new());
    for e in &dataset.episodes {
        tasks
            .values()
            .append_value(dataset.tasks.get(e.task_index).map_or("", String::as_str));
        tasks.append(true);
    }
    t.push("tasks", true, Arc::new(tasks.finish()));
    t.int64("length", dataset.episodes.iter().map(|e| e.len()));
    t.int64("data/chunk_index", placements.iter().map(|p| p.chunk));
    t.int64("data/file_index", placements.iter().map(|p| p.file));
    t.int64("dataset_from_index", placements.iter().map(|p| p.from));
    t.int64(
        "dataset_to_index",
        placements
            .iter()
            .zip(&dataset.episodes)
            .map(|(p, e)| p.from + e.len()),
    );
    t.int64("meta/episodes/chunk_index", std::iter::repeat_n(0, n));
    t.int64("meta/episodes/file_index", std::iter::repeat_n(0, n));
    let per_episode: Vec<Vec<(String, Stats)>> =
        (0..n).map(|i| all_stats(dataset, Some(i))).collect();
    let features = per_episode.first().map_or(0, Vec::len);
    for f in 0..features {
        let name = &per_episode[0][f].0;
        let stat = |pick: &dyn Fn(&Stats) -> Vec<f64>| -> ArrayRef {
            Arc::new(ListArray::from_iter_primitive::<Float64Type, _, _>(
                per_episode
                    .iter()
                    .map(|s| Some(pick(&s[f].1).into_iter().map(Some))),
            ))
        };
        t.push(&format!("stats/{name}/min"), true, stat(&|s| s.min.clone()));
        t.push(&format!("stats/{name}/max"), true, stat(&|s| s.max.clone()));
        t.push(
            &format!("stats/{name}/mean"),
            true,
            stat(&|s| s.mean.clone()),
        );
        t.push(&format!("stats/{name}/std"), true, stat(&|s| s.std.clone()));
        let count = ListArray::from_iter_primitive::<Int64Type, _, _>(
            per_episode
                .iter()
                .map(|s| Some([Some(s[f].1.count as i64)])),
        );
        t.push(&format!("stats/{name}/count"), true, Arc::new(count));
        for q in 0..QUANTILES.len() {
            t.push(
                &format!("stats/{name}/{}", Stats::quantile_key(q)),
                true,
                stat(&|s| s.quantiles[q].clone()),
            );
        }
    }
    t
}

/// The tasks, as pandas writes a frame indexed by the task (how LeRobot
/// reads them back: `tasks.loc[task].task_index`).
fn tasks_table(dataset: &Dataset) -> Table {
    let mut t = Table::new();
    t.int64("task_index", 0..dataset.tasks.len());
    let names: StringArray = dataset.tasks.iter().map(|s| Some(s.as_str())).collect();
    t.push("task", true, Arc::new(names));
    let column = |name: &str, pandas: &str, numpy: &str| json!({"name": name, "field_name": name, "pandas_type": pandas, "numpy_type": numpy, "metadata": null});
    let pandas = json!({
        "index_columns": ["task"],
        "column_indexes": [{"name": null, "field_name": null, "pandas_type": "unicode",
                            "numpy_type": "object", "metadata": {"encoding": "UTF-8"}}],
        "columns": [column("task_index", "int64", "int64"), column("task", "unicode", "object")],
        "creator": {"library": "armctl", "version": env!("CARGO_PKG_VERSION")},
        "pandas_version": "2.2.3",
    });
    t.metadata.insert("pandas".to_string(), pandas.to_string());
    t
}

/// `meta/info.json`.
fn info(dataset: &Dataset, robot_type: Option<&str>) -> Value {
    let vector =
        |names: &[String]| json!({"dtype": "float32", "shape": [names.len()], "names": names});
    let mut features = Map::new();
    features.insert("observation.state".into(), vector(&dataset.state_names));
    features.insert("action".into(), vector(&dataset.action_names));
    features.insert(
        "timestamp".into(),
        json!({"dtype": "float32", "shape": [1], "names": null}),
    );
    for name in INDEX_COLUMNS {
        features.insert(
            name.into(),
            json!({"dtype": "int64", "shape": [1], "names": null}),
        );
    }
    json!({
        "codebase_version": CODEBASE_VERSION,
        "robot_type": robot_type,
        "total_episodes": dataset.episodes.len(),
        "total_frames": dataset.frames(),
        "total_tasks": dataset.tasks.len(),
        "chunks_size": CHUNK_SIZE,
        "data_files_size_in_mb": DATA_FILE_MB,
        "video_files_size_in_mb": 200,
        "fps": dataset.fps,
        "splits": {"train": format!("0:{}", dataset.episodes.len())},
        "data_path": "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet",
        "video_path": null,
        "features": features,
    })
}

/// Every feature's statistics, over episode `only` or all of them.
fn all_stats(dataset: &Dataset, only: Option<usize>) -> Vec<(String, Stats)> {
    let widen = |row: &[f32]| -> Vec<f64> { row.iter().map(|v| f64::from(*v)).collect() };
    let (mut state, mut action) = (Vec::new(), Vec::new());
    // timestamp, then INDEX_COLUMNS' order.
    let mut scalars: [Vec<Vec<f64>>; 5] = Default::default();
    let mut first_index = 0;
    for (i, e) in dataset.episodes.iter().enumerate() {
        if only.is_none_or(|o| o == i) {
            for k in 0..e.len() {
                state.push(widen(&e.state_deg[k]));
                action.push(widen(&e.action_deg[k]));
                let row = [
                    f64::from(e.timestamp_s[k]),
                    k as f64,
                    i as f64,
                    (first_index + k) as f64,
                    e.task_index as f64,
                ];
                for (column, v) in scalars.iter_mut().zip(row) {
                    column.push(vec![v]);
                }
            }
        }
        first_index += e.len();
    }
    let of = |rows: &[Vec<f64>], width| Stats::of(rows.iter().map(Vec::as_slice), width);
    let mut out = vec![
        (
            "observation.state".to_string(),
            of(&state, dataset.state_names.len()),
        ),
        (
            "action".to_string(),
            of(&action, dataset.action_names.len()),
        ),
    ];
    let names = std::iter::once("timestamp").chain(INDEX_COLUMNS);
    for (name, rows) in names.zip(&scalars) {
        out.push((name.to_string(), of(rows, 1)));
    }
    out
}

/// `meta/stats.json`: each feature's statistics by name.
fn stats_json(stats: &[(String, Stats)]) -> Value {
    let mut out = Map::new();
    for (name, s) in stats {
        let mut m = Map::new();
        m.insert("min".into(), json!(s.min));
        m.insert("max".into(), json!(s.max));
        m.insert("mean".into(), json!(s.mean));
        m.insert("std".into(), json!(s.std));
        m.insert("count".into(), json!([s.count]));
        for (q, values) in s.quantiles.iter().enumerate() {
            m.insert(Stats::quantile_key(q), json!(values));
        }
        out.insert(name.clone(), Value::Object(m));
    }
    Value::Object(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::dataset::{ActionSource, Episode};

    fn dataset(lengths: &[usize]) -> Dataset {
        Dataset {
            fps: 10,
            state_names: vec!["a".to_string()],
            action_names: vec!["a".to_string()],
            action_source: ActionSource::NextState,
            tasks: vec!["t".to_string()],
            episodes: lengths
                .iter()
                .map(|&n| Episode {
                    source: "r".to_string(),
                    task_index: 0,
                    timestamp_s: (0..n).map(|k| k as f32 / 10.0).collect(),
                    state_deg: vec![vec![1.0]; n],
                    action_deg: vec![vec![1.0]; n],
                })
                .collect(),
        }
    }

    #[test]
    fn episodes_fill_data_files_in_order_and_are_never_split() {
        // 44 bytes a frame here: 10 frames are 440 bytes.
        let d = dataset(&[10, 10, 10, 30, 5]);
        let p = place(&d, 1000);
        let at: Vec<(usize, usize, usize)> = p.iter().map(|p| (p.chunk, p.file, p.from)).collect();
        assert_eq!(
            at,
            [(0, 0, 0), (0, 0, 10), (0, 1, 20), (0, 2, 30), (0, 3, 60)]
        );
        // A file a chunk holds at most, then the next chunk.
        let p = place(&dataset(&vec![1; CHUNK_SIZE + 1]), 1);
        assert_eq!(
            (p[CHUNK_SIZE - 1].chunk, p[CHUNK_SIZE - 1].file),
            (0, CHUNK_SIZE - 1)
        );
        assert_eq!((p[CHUNK_SIZE].chunk, p[CHUNK_SIZE].file), (1, 0));
    }

    #[test]
    fn a_dataset_is_written_whole_or_not_at_all() {
        let root = std::env::temp_dir().join(format!("armctl-lerobot-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let dir = root.join("ds");
        let written = write(&dataset(&[3, 4]), &dir, Some("arm")).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(written.files.len(), 5);
        for f in &written.files {
            assert!(dir.join(f).is_file(), "{}", f.display());
        }
        assert!(!root.join(".ds.partial").exists());
        assert!(matches!(
            write(&dataset(&[3]), &dir, None),
            Err(LerobotError::Exists(_))
        ));
        // A folder left by an export that was cut off is not written over.
        let other = root.join("other");
        std::fs::create_dir_all(root.join(".other.partial")).unwrap_or_else(|e| panic!("{e}"));
        assert!(matches!(
            write(&dataset(&[3]), &other, None),
            Err(LerobotError::Partial(_))
        ));
        assert!(!other.exists());
        let _ = std::fs::remove_dir_all(&root);
    }
}
