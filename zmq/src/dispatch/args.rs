//! Reading a call's positional arguments the way CoppeliaSim's Lua
//! bindings do: nil (CBOR null) where an argument is missing, integers
//! where numbers are expected and finite floats truncated where integers
//! are (coppeliaSimLib, luaScriptFunctions.cpp, `luaToInt`).

use crate::cbor::Value;

/// CoppeliaSim's text for a missing argument (apiErrors.h).
pub(crate) const MORE_ARGUMENTS: &str = "the function requires more arguments.";
/// CoppeliaSim's text for an argument of the wrong type (apiErrors.h).
pub(crate) const WRONG_TYPE: &str = "one of the function's argument type is not correct.";

/// A call's error text, without the `in sim.f: ` prefix the dispatcher adds.
pub(crate) type ApiResult<T> = Result<T, String>;

/// The arguments of one call.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Args<'a> {
    values: &'a [Value],
}

impl<'a> Args<'a> {
    pub(crate) fn new(values: &'a [Value]) -> Args<'a> {
        Args { values }
    }

    /// Argument `i`, or `None` when it is missing or nil.
    pub(crate) fn get(&self, i: usize) -> Option<&'a Value> {
        self.values.get(i).filter(|v| !v.is_null())
    }

    fn required(&self, i: usize) -> ApiResult<&'a Value> {
        self.get(i).ok_or_else(|| MORE_ARGUMENTS.to_string())
    }

    /// An integer argument (a handle, an option), in i64.
    pub(crate) fn int(&self, i: usize) -> ApiResult<i64> {
        to_int(self.required(i)?)
    }

    /// An integer argument with a default.
    pub(crate) fn int_or(&self, i: usize, default: i64) -> ApiResult<i64> {
        self.get(i).map_or(Ok(default), to_int)
    }

    /// An object handle (an integer in i32's range).
    pub(crate) fn handle(&self, i: usize) -> ApiResult<i32> {
        i32::try_from(self.int(i)?).map_err(|_| WRONG_TYPE.to_string())
    }

    /// A number argument.
    pub(crate) fn number(&self, i: usize) -> ApiResult<f64> {
        match self.required(i)? {
            Value::Int(n) => Ok(*n as f64),
            Value::Float(x) => Ok(*x),
            _ => Err(WRONG_TYPE.to_string()),
        }
    }

    /// A Lua truth value: nil and false are false, anything else true.
    pub(crate) fn truthy(&self, i: usize) -> bool {
        !matches!(self.get(i), None | Some(Value::Bool(false)))
    }

    /// A string argument.
    pub(crate) fn text(&self, i: usize) -> ApiResult<&'a str> {
        match self.required(i)? {
            Value::Text(s) => Ok(s),
            _ => Err(WRONG_TYPE.to_string()),
        }
    }

    /// A string argument whose value is bytes: a text or a byte string
    /// (Lua strings are both).
    pub(crate) fn bytes(&self, i: usize) -> ApiResult<&'a [u8]> {
        match self.required(i)? {
            Value::Text(s) => Ok(s.as_bytes()),
            Value::Bytes(b) => Ok(b),
            _ => Err(WRONG_TYPE.to_string()),
        }
    }

    /// An optional options map (`{noError = true, …}`).
    pub(crate) fn options(&self, i: usize) -> ApiResult<Options<'a>> {
        match self.get(i) {
            None => Ok(Options(None)),
            Some(m @ Value::Map(_)) => Ok(Options(Some(m))),
            // Python sends an empty dict or list alike for "{}".
            Some(Value::Array(a)) if a.is_empty() => Ok(Options(None)),
            Some(_) => Err(WRONG_TYPE.to_string()),
        }
    }
}

fn to_int(v: &Value) -> ApiResult<i64> {
    match v {
        Value::Int(n) => i64::try_from(*n).map_err(|_| WRONG_TYPE.to_string()),
        Value::Float(x) if x.is_finite() && x.abs() < 9.0e18 => Ok(x.trunc() as i64),
        _ => Err(WRONG_TYPE.to_string()),
    }
}

/// An options map; absent keys read as their defaults.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Options<'a>(Option<&'a Value>);

impl Options<'_> {
    /// A boolean option, Lua-truthy.
    pub(crate) fn flag(&self, key: &str) -> bool {
        !matches!(
            self.0.and_then(|m| m.get(key)),
            None | Some(Value::Null | Value::Undefined | Value::Bool(false))
        )
    }

    /// An integer option.
    pub(crate) fn int(&self, key: &str) -> ApiResult<Option<i64>> {
        match self.0.and_then(|m| m.get(key)) {
            None | Some(Value::Null | Value::Undefined) => Ok(None),
            Some(v) => to_int(v).map(Some),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_ints_and_nils_read_as_lua_does() {
        let v = [
            Value::from(3),
            Value::Float(2.9),
            Value::Null,
            Value::text("x"),
            Value::Float(f64::NAN),
        ];
        let a = Args::new(&v);
        assert_eq!(a.int(0), Ok(3));
        assert_eq!(a.int(1), Ok(2), "truncated like luaToInt");
        assert_eq!(a.number(0), Ok(3.0));
        assert_eq!(a.int(2), Err(MORE_ARGUMENTS.into()), "nil is missing");
        assert_eq!(a.int(9), Err(MORE_ARGUMENTS.into()));
        assert_eq!(a.int_or(2, -1), Ok(-1));
        assert_eq!(a.int(3), Err(WRONG_TYPE.into()));
        assert_eq!(a.int(4), Err(WRONG_TYPE.into()), "NaN is no integer");
        assert!(a.truthy(0) && !a.truthy(2) && !a.truthy(9));
        assert_eq!(a.text(3), Ok("x"));
        assert_eq!(a.bytes(3), Ok(&b"x"[..]));
        assert!(a.text(0).is_err());
    }

    #[test]
    fn handles_must_fit_in_i32() {
        let v = [Value::Int(1 << 40)];
        assert_eq!(Args::new(&v).handle(0), Err(WRONG_TYPE.into()));
    }

    #[test]
    fn options_maps() {
        let m = Value::map([("noError", Value::Bool(true)), ("index", Value::from(2))]);
        let v = [m, Value::Array(vec![]), Value::from(1)];
        let a = Args::new(&v);
        let o = a.options(0).unwrap();
        assert!(o.flag("noError") && !o.flag("other"));
        assert_eq!(o.int("index"), Ok(Some(2)));
        assert!(!a.options(1).unwrap().flag("noError"));
        assert!(!a.options(5).unwrap().flag("noError"));
        assert!(a.options(2).is_err());
    }
}
