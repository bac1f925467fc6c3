//! Reading a `.rrd` back with Rerun's own decoder: which entities it holds and how many rows.

use std::collections::BTreeMap;
use std::path::Path;

use rerun::external::re_log_encoding::DecoderApp;
use rerun::external::re_log_types::LogMsg;
use rerun::log::Chunk;

/// Rows per entity path in the recording store of an `.rrd` (blueprint stores excluded), and
/// whether a blueprint was found.
#[derive(Debug, Clone, Default)]
pub struct RrdContents {
    pub rows: BTreeMap<String, usize>,
    pub has_blueprint: bool,
}

/// Decodes every message of `path`; fails on a truncated or corrupt file.
pub fn read_rrd(path: &Path) -> Result<RrdContents, String> {
    let file =
        std::fs::File::open(path).map_err(|e| format!("cannot open {}: {e}", path.display()))?;
    let decoder = DecoderApp::decode_eager(std::io::BufReader::new(file))
        .map_err(|e| format!("{} is not a readable recording: {e}", path.display()))?;
    let mut contents = RrdContents::default();
    for msg in decoder {
        let msg = msg.map_err(|e| format!("{}: {e}", path.display()))?;
        if let LogMsg::ArrowMsg(store, arrow) = &msg {
            if store.kind() == rerun::StoreKind::Blueprint {
                contents.has_blueprint = true;
                continue;
            }
            let chunk =
                Chunk::from_arrow_msg(arrow).map_err(|e| format!("{}: {e}", path.display()))?;
            *contents
                .rows
                .entry(chunk.entity_path().to_string())
                .or_default() += chunk.num_rows();
        }
    }
    Ok(contents)
}
