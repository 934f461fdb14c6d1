//! JSON Schemas of the Foxglove message types the log writes, trimmed to
//! the fields it fills (the full ones are in Foxglove's `foxglove/schemas`
//! repository, `schemas/jsonschema`).

/// The JSON Schema text for Foxglove schema `name`.
pub(super) fn json_schema(name: &str) -> String {
    let properties = match name {
        "foxglove.LaserScan" => {
            r#""timestamp":{"type":"object"},"frame_id":{"type":"string"},"pose":{"type":"object"},"start_angle":{"type":"number"},"end_angle":{"type":"number"},"ranges":{"type":"array","items":{"type":"number"}},"intensities":{"type":"array","items":{"type":"number"}}"#
        }
        "foxglove.FrameTransform" => {
            r#""timestamp":{"type":"object"},"parent_frame_id":{"type":"string"},"child_frame_id":{"type":"string"},"translation":{"type":"object"},"rotation":{"type":"object"}"#
        }
        "foxglove.PoseInFrame" => {
            r#""timestamp":{"type":"object"},"frame_id":{"type":"string"},"pose":{"type":"object"}"#
        }
        "foxglove.Grid" => {
            r#""timestamp":{"type":"object"},"frame_id":{"type":"string"},"pose":{"type":"object"},"column_count":{"type":"integer"},"cell_size":{"type":"object"},"row_stride":{"type":"integer"},"cell_stride":{"type":"integer"},"fields":{"type":"array"},"data":{"type":"string","contentEncoding":"base64"}"#
        }
        _ => r#""deletions":{"type":"array"},"entities":{"type":"array"}"#,
    };
    format!(r#"{{"title":"{name}","type":"object","properties":{{{properties}}}}}"#)
}
