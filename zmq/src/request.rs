//! Remote API requests: the CBOR map `{func, args, argsL, uuid, ver, lang,
//! timeout}` that the Python client 2.0.4 sends (its `_send`), read the
//! way CoppeliaSim's add-on reads it (`ZMQ remote API server.lua`,
//! `handleQueue` and `handleRequest`).

use std::time::Duration;

use crate::cbor::{decode, CborLimits, Value};
use crate::error::{Error, Result};

/// Most positional arguments a request may carry (no `sim` function takes more than a dozen).
pub const MAX_ARGS: usize = 64;
/// Longest function name, bytes.
pub const MAX_FUNC_LEN: usize = 256;
/// Longest client uuid, bytes (`str(uuid.uuid4())` has 36).
pub const MAX_UUID_LEN: usize = 64;
/// Longest per-client idle time-out a client may ask for.
pub const MAX_TIMEOUT: Duration = Duration::from_secs(24 * 3600);

/// One decoded request.
#[derive(Debug, Clone, PartialEq)]
pub enum Request {
    /// A call of `func` (a `sim.*` function, a `zmqRemoteApi.*` bootstrap
    /// function or a control word such as `_*end*_`).
    Call(Call),
    /// A request without `uuid`: a protocol-1 client (CoppeliaSim 4.5 and older).
    Version1,
    /// An `eval` request (Lua source), which simx does not run.
    Eval,
}

/// A call from a client.
#[derive(Debug, Clone, PartialEq)]
pub struct Call {
    /// The fully qualified function name, e.g. `sim.getObject`.
    pub func: String,
    /// The positional arguments, cut or padded with nulls to `argsL`.
    pub args: Vec<Value>,
    /// The client's identity, fixed for the life of a `RemoteAPIClient`.
    pub uuid: String,
    /// The idle time-out the client asked for (first request only), at most [`MAX_TIMEOUT`].
    pub timeout: Option<Duration>,
}

/// Decode and check a request body.
pub fn parse_request(bytes: &[u8], limits: &CborLimits) -> Result<Request> {
    let value = decode(bytes, limits)?;
    let Value::Map(pairs) = &value else {
        return Err(Error::Request(format!(
            "a request must be a map, not {}",
            value.type_name()
        )));
    };
    check_keys(pairs)?;
    let text = |key: &str, max: usize| -> Result<Option<String>> {
        match value.get(key) {
            None | Some(Value::Null) => Ok(None),
            Some(Value::Text(s)) if s.len() <= max => Ok(Some(s.clone())),
            Some(Value::Text(s)) => Err(Error::Request(format!(
                "{key} of {} bytes (at most {max})",
                s.len()
            ))),
            Some(v) => Err(Error::Request(format!(
                "{key} must be a string, not {}",
                v.type_name()
            ))),
        }
    };
    let func = text("func", MAX_FUNC_LEN)?.filter(|f| !f.is_empty());
    let Some(uuid) = text("uuid", MAX_UUID_LEN)? else {
        return Ok(Request::Version1);
    };
    let Some(func) = func else {
        if value.get("eval").is_some() {
            return Ok(Request::Eval);
        }
        return Err(Error::Request("a request without func".into()));
    };
    Ok(Request::Call(Call {
        func,
        args: args(value.get("args"), value.get("argsL"))?,
        uuid,
        timeout: timeout(value.get("timeout"))?,
    }))
}

/// Keys must be text and appear once.
fn check_keys(pairs: &[(Value, Value)]) -> Result<()> {
    for (i, (k, _)) in pairs.iter().enumerate() {
        let Some(key) = k.as_str() else {
            return Err(Error::Request(format!(
                "a request key must be a string, not {}",
                k.type_name()
            )));
        };
        if pairs[..i]
            .iter()
            .any(|(other, _)| other.as_str() == Some(key))
        {
            return Err(Error::Request(format!("key {key:?} appears twice")));
        }
    }
    Ok(())
}

/// `args` as Lua's `unpack(args, 1, argsL)` sees it: cut or padded with nil to `argsL`.
fn args(args: Option<&Value>, count: Option<&Value>) -> Result<Vec<Value>> {
    let mut args = match args {
        None | Some(Value::Null) => Vec::new(),
        Some(Value::Array(items)) => items.clone(),
        Some(v) => {
            return Err(Error::Request(format!(
                "args must be an array, not {}",
                v.type_name()
            )))
        }
    };
    let count = match count {
        None | Some(Value::Null) => args.len(),
        Some(Value::Int(n)) if (0..=MAX_ARGS as i128).contains(n) => *n as usize,
        Some(v) => {
            return Err(Error::Request(format!(
                "argsL must be an integer from 0 to {MAX_ARGS}, not {v:?}"
            )))
        }
    };
    if args.len() > MAX_ARGS {
        return Err(Error::Request(format!(
            "{} arguments (at most {MAX_ARGS})",
            args.len()
        )));
    }
    args.resize(count, Value::Null);
    Ok(args)
}

fn timeout(v: Option<&Value>) -> Result<Option<Duration>> {
    let secs = match v {
        None | Some(Value::Null) => return Ok(None),
        Some(Value::Int(n)) if *n >= 0 => *n as f64,
        Some(Value::Float(x)) if *x >= 0.0 => *x,
        Some(v) => {
            return Err(Error::Request(format!(
                "timeout must be a number of seconds, not {v:?}"
            )))
        }
    };
    Ok(Some(Duration::from_secs_f64(
        secs.min(MAX_TIMEOUT.as_secs_f64()),
    )))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cbor::encode;

    fn req(pairs: Vec<(&str, Value)>) -> Result<Request> {
        parse_request(&encode(&Value::map(pairs)), &CborLimits::default())
    }

    fn uuid() -> (&'static str, Value) {
        ("uuid", Value::text("c06b3832-5008-4cbb-b372-46ff92cacfe5"))
    }

    #[test]
    fn the_first_request_of_a_session() {
        let r = req(vec![
            ("func", Value::text("zmqRemoteApi.require")),
            ("args", Value::Array(vec![Value::text("sim")])),
            ("argsL", Value::from(1)),
            uuid(),
            ("ver", Value::from(2)),
            ("lang", Value::text("python")),
            ("timeout", Value::from(600)),
        ])
        .unwrap();
        let Request::Call(c) = r else { panic!("{r:?}") };
        assert_eq!(c.func, "zmqRemoteApi.require");
        assert_eq!(c.args, vec![Value::text("sim")]);
        assert_eq!(c.timeout, Some(Duration::from_secs(600)));
    }

    #[test]
    fn args_follow_args_l_like_lua_unpack() {
        let call = |args: Vec<Value>, n: i32| match req(vec![
            ("func", Value::text("sim.f")),
            ("args", Value::Array(args)),
            ("argsL", Value::from(n)),
            uuid(),
        ]) {
            Ok(Request::Call(c)) => c.args,
            other => panic!("{other:?}"),
        };
        assert_eq!(
            call(vec![Value::from(1)], 3),
            vec![Value::from(1), Value::Null, Value::Null]
        );
        assert_eq!(
            call(vec![Value::from(1), Value::from(2)], 1),
            vec![Value::from(1)]
        );
        assert_eq!(call(vec![Value::Null], 1), vec![Value::Null]);
    }

    #[test]
    fn missing_uuid_is_a_version_1_client_and_eval_is_recognised() {
        assert_eq!(
            req(vec![("func", Value::text("sim.getObject"))]).unwrap(),
            Request::Version1
        );
        assert_eq!(
            req(vec![("eval", Value::text("return 1")), uuid()]).unwrap(),
            Request::Eval
        );
    }

    #[test]
    fn malformed_requests_are_refused_with_a_reason() {
        let bad: Vec<Vec<(&str, Value)>> = vec![
            vec![uuid()],
            vec![("func", Value::from(3)), uuid()],
            vec![
                ("func", Value::text("sim.f")),
                ("args", Value::text("x")),
                uuid(),
            ],
            vec![
                ("func", Value::text("sim.f")),
                ("argsL", Value::from(-1)),
                uuid(),
            ],
            vec![
                ("func", Value::text("sim.f")),
                ("argsL", Value::from(65)),
                uuid(),
            ],
            vec![
                ("func", Value::text("sim.f")),
                ("args", Value::Array(vec![Value::Null; 65])),
                uuid(),
            ],
            vec![("func", Value::text("x".repeat(MAX_FUNC_LEN + 1))), uuid()],
            vec![
                ("func", Value::text("sim.f")),
                ("uuid", Value::text("u".repeat(65))),
            ],
            vec![
                ("func", Value::text("sim.f")),
                ("timeout", Value::text("soon")),
                uuid(),
            ],
            vec![
                ("func", Value::text("sim.f")),
                ("func", Value::text("sim.g")),
                uuid(),
            ],
        ];
        for pairs in bad {
            let shown = format!("{pairs:?}");
            assert!(matches!(req(pairs), Err(Error::Request(_))), "{shown}");
        }
        let array = encode(&Value::Array(vec![]));
        assert!(parse_request(&array, &CborLimits::default()).is_err());
        let int_key = encode(&Value::Map(vec![(Value::from(1), Value::Null)]));
        assert!(parse_request(&int_key, &CborLimits::default()).is_err());
    }

    #[test]
    fn a_huge_timeout_is_capped() {
        let Request::Call(c) = req(vec![
            ("func", Value::text("sim.f")),
            uuid(),
            ("timeout", Value::from(u64::MAX)),
        ])
        .unwrap() else {
            panic!()
        };
        assert_eq!(c.timeout, Some(MAX_TIMEOUT));
    }
}
