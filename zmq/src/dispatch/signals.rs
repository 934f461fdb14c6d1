//! Signals, and the 4.8+ properties that carry them.
//!
//! simx has one store of integer, float and string signals (the native
//! protocol's). Legacy `sim.set/get/clear…Signal` calls use it by name.
//! CoppeliaSim 4.8 keeps legacy signals as scene properties named
//! `signal.ILEGACY.<name>` (integers), `signal.FLEGACY.<name>` (floats) and
//! `signal.SLEGACY.<name>` (strings) (coppeliaSimLib v4.9.0,
//! simInternal-old.cpp, `simSetInt32Signal_internal` and siblings), apart
//! from the `signal.<name>` properties a 4.8 client sets itself. simx maps
//! both the same way: a legacy-prefixed property is the legacy signal of
//! that name, any other `signal.<name>` the native signal named
//! `signal.<name>`, so the two name spaces stay apart as in CoppeliaSim.

use simx_protocol::{Call, SignalKind, SignalValue, MAX_NAME_LEN};

use super::args::{ApiResult, Args, WRONG_TYPE};
use super::then::{Missing, Read, Then};
use super::{Ctx, Step};
use crate::consts::HANDLE_SCENE;

/// The kinds of native signal.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Int,
    Float,
    Bytes,
}

fn checked_name(name: &str) -> ApiResult<String> {
    if name.len() > MAX_NAME_LEN {
        return Err(format!(
            "signal names are at most {MAX_NAME_LEN} bytes; this one has {}",
            name.len()
        ));
    }
    Ok(name.to_string())
}

fn set(kind: Kind, name: String, args: Args<'_>, value_at: usize) -> ApiResult<Step> {
    let value = match kind {
        Kind::Int => {
            let value = i32::try_from(args.int(value_at)?).map_err(|_| WRONG_TYPE.to_string())?;
            SignalValue::Integer(value)
        }
        Kind::Float => SignalValue::Float(args.number(value_at)?),
        Kind::Bytes => SignalValue::String(args.bytes(value_at)?.to_vec()),
    };
    let call = Call::SetSignal { name, value };
    Ok(Step::native(vec![call], Then::Unit))
}

fn get(kind: Kind, name: String, read: Read, missing: Missing) -> ApiResult<Step> {
    let call = Call::GetSignal {
        kind: native_kind(kind),
        name,
    };
    Ok(Step::native(vec![call], Then::Signal { read, missing }))
}

fn clear(kind: Kind, name: String) -> Call {
    Call::ClearSignal {
        kind: native_kind(kind),
        name,
    }
}

/// The native namespace of a kind of signal.
fn native_kind(kind: Kind) -> SignalKind {
    match kind {
        Kind::Int => SignalKind::Integer,
        Kind::Float => SignalKind::Float,
        Kind::Bytes => SignalKind::String,
    }
}

/// A legacy clear: nil clears every signal of the kind (native empty name).
fn legacy_clear(kind: Kind, args: Args<'_>) -> ApiResult<Step> {
    let name = match args.get(0) {
        None => String::new(),
        Some(_) => checked_name(args.text(0)?)?,
    };
    Ok(Step::native(vec![clear(kind, name)], Then::Unit))
}

/// `sim.setInt32Signal(name, value)`.
pub(crate) fn set_int32_signal(_: &mut Ctx<'_>, args: Args<'_>) -> ApiResult<Step> {
    set(Kind::Int, checked_name(args.text(0)?)?, args, 1)
}

/// `sim.getInt32Signal(name)`: the value, or `None` if there is none.
pub(crate) fn get_int32_signal(_: &mut Ctx<'_>, args: Args<'_>) -> ApiResult<Step> {
    get(
        Kind::Int,
        checked_name(args.text(0)?)?,
        Read::Int,
        Missing::Nothing,
    )
}

/// `sim.clearInt32Signal(name)`.
pub(crate) fn clear_int32_signal(_: &mut Ctx<'_>, args: Args<'_>) -> ApiResult<Step> {
    legacy_clear(Kind::Int, args)
}

/// `sim.setFloatSignal(name, value)`.
pub(crate) fn set_float_signal(_: &mut Ctx<'_>, args: Args<'_>) -> ApiResult<Step> {
    set(Kind::Float, checked_name(args.text(0)?)?, args, 1)
}

/// `sim.getFloatSignal(name)`.
pub(crate) fn get_float_signal(_: &mut Ctx<'_>, args: Args<'_>) -> ApiResult<Step> {
    get(
        Kind::Float,
        checked_name(args.text(0)?)?,
        Read::Float,
        Missing::Nothing,
    )
}

/// `sim.clearFloatSignal(name)`.
pub(crate) fn clear_float_signal(_: &mut Ctx<'_>, args: Args<'_>) -> ApiResult<Step> {
    legacy_clear(Kind::Float, args)
}

/// `sim.setStringSignal(name, value)` and `sim.setBufferSignal`: text or bytes, stored raw.
pub(crate) fn set_string_signal(_: &mut Ctx<'_>, args: Args<'_>) -> ApiResult<Step> {
    set(Kind::Bytes, checked_name(args.text(0)?)?, args, 1)
}

/// `sim.getStringSignal(name)`: text (bytes if the value is not UTF-8).
pub(crate) fn get_string_signal(_: &mut Ctx<'_>, args: Args<'_>) -> ApiResult<Step> {
    get(
        Kind::Bytes,
        checked_name(args.text(0)?)?,
        Read::Text,
        Missing::Nothing,
    )
}

/// `sim.getBufferSignal(name)`: bytes.
pub(crate) fn get_buffer_signal(_: &mut Ctx<'_>, args: Args<'_>) -> ApiResult<Step> {
    get(
        Kind::Bytes,
        checked_name(args.text(0)?)?,
        Read::Bytes,
        Missing::Nothing,
    )
}

/// `sim.clearStringSignal(name)` and `sim.clearBufferSignal`.
pub(crate) fn clear_string_signal(_: &mut Ctx<'_>, args: Args<'_>) -> ApiResult<Step> {
    legacy_clear(Kind::Bytes, args)
}

/// The native signal a property names: (kind forced by a legacy prefix, native name).
fn property(args: Args<'_>) -> ApiResult<(Option<Kind>, String)> {
    if args.int(0)? != HANDLE_SCENE {
        return Err("simx keeps properties on sim.handle_scene only (signal.* properties)".into());
    }
    let name = args.text(1)?;
    let Some(rest) = name.strip_prefix("signal.") else {
        return Err("property is unknown.".into());
    };
    let legacy = [
        ("ILEGACY.", Kind::Int),
        ("FLEGACY.", Kind::Float),
        ("DLEGACY.", Kind::Float),
        ("SLEGACY.", Kind::Bytes),
    ]
    .into_iter()
    .find_map(|(prefix, kind)| rest.strip_prefix(prefix).map(|n| (kind, n)));
    match legacy {
        Some((_, "")) => Err("invalid property name.".into()),
        Some((kind, n)) => Ok((Some(kind), checked_name(n)?)),
        None if rest.is_empty() => Err("invalid property name.".into()),
        None => Ok((None, checked_name(name)?)),
    }
}

/// The property's native name if it may hold a value of `kind`.
fn property_of_kind(args: Args<'_>, kind: Kind) -> ApiResult<String> {
    match property(args)? {
        (Some(k), _) if k != kind => Err("property type mismatch.".into()),
        (_, name) => Ok(name),
    }
}

fn set_property(args: Args<'_>, kind: Kind) -> ApiResult<Step> {
    set(kind, property_of_kind(args, kind)?, args, 2)
}

fn get_property(args: Args<'_>, kind: Kind, read: Read) -> ApiResult<Step> {
    let name = property_of_kind(args, kind)?;
    let missing = if args.options(2)?.flag("noError") {
        Missing::Null
    } else {
        Missing::Error
    };
    get(kind, name, read, missing)
}

/// `sim.setIntProperty(sim.handle_scene, "signal.<name>", value, options)`.
pub(crate) fn set_int_property(_: &mut Ctx<'_>, args: Args<'_>) -> ApiResult<Step> {
    set_property(args, Kind::Int)
}

/// `sim.getIntProperty(sim.handle_scene, "signal.<name>", {noError})`.
pub(crate) fn get_int_property(_: &mut Ctx<'_>, args: Args<'_>) -> ApiResult<Step> {
    get_property(args, Kind::Int, Read::Int)
}

/// `sim.setFloatProperty(sim.handle_scene, "signal.<name>", value, options)`.
pub(crate) fn set_float_property(_: &mut Ctx<'_>, args: Args<'_>) -> ApiResult<Step> {
    set_property(args, Kind::Float)
}

/// `sim.getFloatProperty(sim.handle_scene, "signal.<name>", {noError})`.
pub(crate) fn get_float_property(_: &mut Ctx<'_>, args: Args<'_>) -> ApiResult<Step> {
    get_property(args, Kind::Float, Read::Float)
}

/// `sim.setStringProperty(sim.handle_scene, "signal.<name>", text, options)`.
pub(crate) fn set_string_property(_: &mut Ctx<'_>, args: Args<'_>) -> ApiResult<Step> {
    args.text(2)?;
    set_property(args, Kind::Bytes)
}

/// `sim.getStringProperty(sim.handle_scene, "signal.<name>", {noError})`.
pub(crate) fn get_string_property(_: &mut Ctx<'_>, args: Args<'_>) -> ApiResult<Step> {
    get_property(args, Kind::Bytes, Read::Text)
}

/// `sim.setBufferProperty(sim.handle_scene, "signal.<name>", bytes, options)`.
pub(crate) fn set_buffer_property(_: &mut Ctx<'_>, args: Args<'_>) -> ApiResult<Step> {
    set_property(args, Kind::Bytes)
}

/// `sim.getBufferProperty(sim.handle_scene, "signal.<name>", {noError})`.
pub(crate) fn get_buffer_property(_: &mut Ctx<'_>, args: Args<'_>) -> ApiResult<Step> {
    get_property(args, Kind::Bytes, Read::Bytes)
}

/// `sim.removeProperty(sim.handle_scene, "signal.<name>", options)`: a
/// legacy-prefixed name clears that kind; any other clears every kind of
/// that name (a property has one value, of whatever kind it was set as).
pub(crate) fn remove_property(_: &mut Ctx<'_>, args: Args<'_>) -> ApiResult<Step> {
    let calls = match property(args)? {
        (Some(kind), name) => vec![clear(kind, name)],
        (None, name) => [Kind::Int, Kind::Float, Kind::Bytes]
            .into_iter()
            .map(|k| clear(k, name.clone()))
            .collect(),
    };
    Ok(Step::native(calls, Then::Ignore))
}
