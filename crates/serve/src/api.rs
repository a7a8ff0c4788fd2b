//! `POST /api/run`: a scenario as a JSON object with the TOML keys of `peristalsis run`,
//! answered with what `peristalsis run` prints (`summary_json`, or the CSV / table of
//! `format`). The object is written as TOML text, one key a line, and parsed by the library's
//! scenario parser, so validation and messages are those of `run`; an error that the library
//! locates (`<inline>:LINE…` or ``key `K` ``) is answered 400 with the key as `option`.
//!
//! Statuses: 200 the result; 400 bad JSON, a value that is not a scalar or an array, a key
//! naming a file (`gait-csv`, `coefficients-json`, `out`), or what `run` refuses; 413 a body
//! over [`crate::MAX_BODY_BYTES`]; 422 a size above an interactive cap ([`CAPS`]); 503 the
//! time limit passed (waiting for a slot or computing); 500 a failure inside the library.

use crate::AppState;
use axum::body::Bytes;
use axum::extract::State;
use axum::extract::rejection::BytesRejection;
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use peristalsis::args::{Format, SolverArg};
use peristalsis::output::{summary_json, table_text};
use peristalsis::scenario::{Scenario, Source, parse_scenario};
use serde_json::{Map, Value, json};

/// Keys that name files: the API reads and writes none.
pub const PATH_KEYS: [&str; 3] = ["gait-csv", "coefficients-json", "out"];

/// One interactive cap: `option` of `command` at most `max` (a product of options where
/// `option` names several, e.g. `segments*harmonics`).
#[derive(Debug, Clone, Copy)]
pub struct Cap {
    pub command: &'static str,
    pub option: &'static str,
    pub max: u64,
    pub why: &'static str,
}

/// The interactive caps of the API (the command line has only the library's limits). Each keeps
/// one computation within seconds on a 2-core machine; `GET /api/caps` lists them.
pub const CAPS: [Cap; 12] = [
    Cap {
        command: "gait",
        option: "segments",
        max: 1_000_000,
        why: "the structured solver is O(N log N): about a second at 10⁶",
    },
    Cap {
        command: "gait",
        option: "segments (solver = dense)",
        max: 1000,
        why: "the dense solver is O(N³): about a second at 1000",
    },
    Cap {
        command: "gait",
        option: "band",
        max: 16,
        why: "each further gait of the band is another eigenpair",
    },
    Cap {
        command: "gait",
        option: "segments*field-samples",
        max: 1_000_000,
        why: "the strain field of format = csv has N × field-samples values",
    },
    Cap {
        command: "simulate",
        option: "segments",
        max: 10_000,
        why: "eq. (11) is integrated over all N segments (O(N²) at p = inf)",
    },
    Cap {
        command: "simulate",
        option: "periods*samples-per-period",
        max: 1_000_000,
        why: "the trajectory of format = csv has this many rows (the summary integrates one period)",
    },
    Cap {
        command: "wave",
        option: "samples",
        max: 10_000,
        why: "each sample is a quadrature of eq. (5): about 0.3 ms",
    },
    Cap {
        command: "fang",
        option: "segments",
        max: 200,
        why: "each start is O(N³)",
    },
    Cap {
        command: "fang",
        option: "starts",
        max: 100,
        why: "each start is a local optimisation",
    },
    Cap {
        command: "optimize",
        option: "segments*harmonics",
        max: 160,
        why: "2NK unknowns with a dense Newton step: about 2 s at N·K = 160",
    },
    Cap {
        command: "load-curve",
        option: "points",
        max: 1000,
        why: "each force is a nonlinear simulation",
    },
    Cap {
        command: "load-curve",
        option: "segments",
        max: 10_000,
        why: "each force integrates eq. (11) over all N segments",
    },
];

fn cap(command: &str, option: &str) -> u64 {
    CAPS.iter()
        .find(|c| c.command == command && c.option == option)
        .map(|c| c.max)
        .expect("a declared cap")
}

/// An answer other than 200: status and the JSON body `{"error", "option"[, "cap"]}`.
#[derive(Debug, Clone, PartialEq)]
pub struct ApiError {
    pub status: StatusCode,
    pub error: String,
    pub option: Option<String>,
    pub cap: Option<u64>,
}

impl ApiError {
    fn bad(error: impl Into<String>, option: Option<&str>) -> Self {
        Self {
            status: StatusCode::BAD_REQUEST,
            error: error.into(),
            option: option.map(str::to_owned),
            cap: None,
        }
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let mut body = json!({"error": self.error, "option": self.option});
        if let Some(c) = self.cap {
            body["cap"] = json!(c);
        }
        (self.status, axum::Json(body)).into_response()
    }
}

/// The scenario of a JSON object as TOML text, one key a line in the map's order (sorted: the
/// workspace's serde_json keeps no insertion order), and the
/// key of each line (for mapping located errors back to keys).
pub fn scenario_toml(obj: &Map<String, Value>) -> Result<(String, Vec<String>), ApiError> {
    let mut text = String::new();
    let mut keys = Vec::new();
    for (key, value) in obj {
        if PATH_KEYS.contains(&key.as_str()) {
            return Err(ApiError::bad(
                format!(
                    "key `{key}` names a file: the web API reads and writes no files (run such a scenario with `peristalsis run`)"
                ),
                Some(key),
            ));
        }
        let v = toml_value(key, value)?;
        let mut one = toml::Table::new();
        one.insert(key.clone(), v);
        let line = toml::to_string(&one)
            .map_err(|e| ApiError::bad(format!("key `{key}`: {e}"), Some(key)))?;
        if line.trim_end().contains('\n') {
            return Err(ApiError::bad(
                format!("key `{key}`: the value must fit on one line"),
                Some(key),
            ));
        }
        text.push_str(line.trim_end());
        text.push('\n');
        keys.push(key.clone());
    }
    Ok((text, keys))
}

/// A JSON value as the TOML value of `key`: numbers, strings, booleans and arrays of them.
fn toml_value(key: &str, v: &Value) -> Result<toml::Value, ApiError> {
    Ok(match v {
        Value::Bool(b) => toml::Value::Boolean(*b),
        Value::String(s) => toml::Value::String(s.clone()),
        Value::Number(n) => {
            if let Some(i) = n.as_i64() {
                toml::Value::Integer(i)
            } else if n.is_f64() {
                toml::Value::Float(n.as_f64().expect("an f64"))
            } else {
                return Err(ApiError::bad(
                    format!("key `{key}`: {n} is too large an integer (at most 2⁶³ − 1)"),
                    Some(key),
                ));
            }
        }
        Value::Array(a) => toml::Value::Array(
            a.iter()
                .map(|x| match x {
                    Value::Array(_) | Value::Object(_) => Err(ApiError::bad(
                        format!("key `{key}`: an array holds numbers, strings or booleans"),
                        Some(key),
                    )),
                    x => toml_value(key, x),
                })
                .collect::<Result<_, _>>()?,
        ),
        Value::Null => {
            return Err(ApiError::bad(
                format!("key `{key}`: null is not a value; leave the key out for its default"),
                Some(key),
            ));
        }
        Value::Object(_) => {
            return Err(ApiError::bad(
                format!(
                    "key `{key}`: a value is a number, string, boolean or array (tables such as a sweep's [grid] are not served; use `peristalsis sweep`)"
                ),
                Some(key),
            ));
        }
    })
}

/// The key a library error concerns: the key on the line `<inline>:LINE` names, else the
/// first ``key `K` `` of the message.
pub fn error_option(message: &str, keys: &[String]) -> Option<String> {
    // serde locates a missing key at the start of the text: name the key itself
    if let Some(at) = message.find("missing field `") {
        let rest = &message[at + 15..];
        if let Some(end) = rest.find('`') {
            return Some(rest[..end].to_owned());
        }
    }
    if let Some(at) = message.find("<inline>:") {
        let digits: String = message[at + 9..]
            .chars()
            .take_while(|c| c.is_ascii_digit())
            .collect();
        if let Ok(line) = digits.parse::<usize>()
            && let Some(k) = keys.get(line.wrapping_sub(1))
        {
            return Some(k.clone());
        }
    }
    let at = message.find("key `")?;
    let rest = &message[at + 5..];
    rest.find('`').map(|end| rest[..end].to_owned())
}

/// Refuses sizes above the interactive caps (422, naming the option and the cap).
pub fn check_caps(s: &Scenario, tables: bool) -> Result<(), ApiError> {
    let over = |command: &str, option: &str, key: &str, given: u64| -> Result<(), ApiError> {
        let max = cap(command, option);
        if given > max {
            return Err(ApiError {
                status: StatusCode::UNPROCESSABLE_ENTITY,
                error: format!(
                    "{option} = {given} is above the interactive cap of {command} here ({max}); run it with `peristalsis run`"
                ),
                option: Some(key.to_owned()),
                cap: Some(max),
            });
        }
        Ok(())
    };
    let n64 = |n: usize| n as u64;
    match s {
        Scenario::Gait(a) => {
            over("gait", "segments", "segments", n64(a.segments))?;
            // a heterogeneous body is solved densely whatever the solver option says
            if a.solver == SolverArg::Dense || a.has_body_options() {
                over(
                    "gait",
                    "segments (solver = dense)",
                    "segments",
                    n64(a.segments),
                )?;
            }
            if let Some(k) = a.band {
                over("gait", "band", "band", n64(k))?;
            }
            if tables {
                let values = n64(a.segments).saturating_mul(n64(a.field_samples));
                over("gait", "segments*field-samples", "field-samples", values)?;
            }
        }
        Scenario::Simulate(a) => {
            let n = a.segments.unwrap_or(0).max(a.amplitudes.len());
            over("simulate", "segments", "segments", n64(n))?;
            // the summary integrates one period whatever `periods` is; the trajectory of
            // format = csv has periods × samples-per-period rows
            if tables {
                let samples = n64(a.periods).saturating_mul(n64(a.samples_per_period));
                over("simulate", "periods*samples-per-period", "periods", samples)?;
            }
        }
        Scenario::Wave(a) => over("wave", "samples", "samples", n64(a.samples))?,
        Scenario::Fang(a) => {
            over("fang", "segments", "segments", n64(a.segments))?;
            over("fang", "starts", "starts", n64(a.starts))?;
        }
        Scenario::Optimize(a) => {
            let nk = n64(a.segments).saturating_mul(n64(a.harmonics));
            over("optimize", "segments*harmonics", "harmonics", nk)?;
        }
        Scenario::LoadCurve(a) => {
            over("load-curve", "points", "points", n64(a.points))?;
            let n = n64(a.segments.unwrap_or(0));
            over("load-curve", "segments", "segments", n)?;
        }
    }
    Ok(())
}

/// A parsed request: the scenario, its TOML source and the format to answer in.
pub struct Request {
    pub scenario: Scenario,
    pub source: Source,
    pub format: Format,
    pub keys: Vec<String>,
}

/// Parses a request body (JSON object with TOML keys) as `peristalsis run` parses a file.
pub fn parse_request(body: &[u8]) -> Result<Request, ApiError> {
    let value: Value = serde_json::from_slice(body)
        .map_err(|e| ApiError::bad(format!("the body is not valid JSON: {e}"), None))?;
    let Value::Object(obj) = value else {
        return Err(ApiError::bad(
            "the body must be a JSON object: the scenario's keys and values, e.g. {\"command\": \"gait\", \"segments\": 15, \"length\": 1, \"p\": 100, \"w\": 1}",
            None,
        ));
    };
    let (text, keys) = scenario_toml(&obj)?;
    let source = Source::inline(text);
    let mut scenario = parse_scenario(&source).map_err(|e| {
        let msg = format!("{e:#}");
        let option = e
            .key()
            .map(str::to_owned)
            .or_else(|| error_option(&msg, &keys));
        ApiError::bad(msg, option.as_deref())
    })?;
    // what `run` prints as JSON unless the scenario asks for csv or table
    let format = if obj.contains_key("format") {
        *scenario.outputs().0
    } else {
        Format::Json
    };
    check_caps(&scenario, format == Format::Csv)?;
    Ok(Request {
        scenario,
        source,
        format,
        keys,
    })
}

/// Computes a parsed request (on the calling thread): the response body and its content type.
pub fn compute(req: &Request) -> Result<(String, &'static str), ApiError> {
    let tables = req.format == Format::Csv;
    let c = req
        .scenario
        .compute(Some(&req.source), tables)
        .map_err(|e| {
            let msg = format!("{e:#}");
            let option = e
                .key()
                .map(str::to_owned)
                .or_else(|| error_option(&msg, &req.keys));
            ApiError::bad(msg, option.as_deref())
        })?;
    let internal = |e: peristalsis::Error| ApiError {
        status: StatusCode::INTERNAL_SERVER_ERROR,
        error: format!("{e:#}"),
        option: None,
        cap: None,
    };
    Ok(match req.format {
        Format::Json => (
            summary_json(&c.summary).map_err(internal)?,
            "application/json",
        ),
        Format::Csv => (
            c.tables.first().map(|t| t.1.to_csv()).unwrap_or_default(),
            "text/csv; charset=utf-8",
        ),
        Format::Table => (table_text(&c.summary), "text/plain; charset=utf-8"),
    })
}

/// `POST /api/run`.
pub async fn run(State(st): State<AppState>, body: Result<Bytes, BytesRejection>) -> Response {
    let body = match body {
        Ok(b) => b,
        Err(r) => {
            let status = r.status();
            let error = if status == StatusCode::PAYLOAD_TOO_LARGE {
                format!(
                    "the body is over the limit of {} bytes",
                    crate::MAX_BODY_BYTES
                )
            } else {
                r.body_text()
            };
            return ApiError {
                status,
                error,
                option: None,
                cap: None,
            }
            .into_response();
        }
    };
    let req = match parse_request(&body) {
        Ok(r) => r,
        Err(e) => return e.into_response(),
    };
    let limit = st.limits.timeout;
    let deadline = tokio::time::Instant::now() + limit;
    let unavailable = |error: String| {
        ApiError {
            status: StatusCode::SERVICE_UNAVAILABLE,
            error,
            option: None,
            cap: None,
        }
        .into_response()
    };
    let Ok(permit) = tokio::time::timeout_at(deadline, st.slots.clone().acquire_owned()).await
    else {
        return unavailable(format!(
            "all {} computation slots stayed busy for the server's time limit of {} s per request; try again",
            st.limits.max_concurrent,
            limit.as_secs_f64()
        ));
    };
    let permit = permit.expect("the semaphore is never closed");
    // the slot is held until the computation ends, even past the time limit (a computation
    // cannot be interrupted; the caps bound how long it takes)
    let work = tokio::task::spawn_blocking(move || {
        let _permit = permit;
        compute(&req)
    });
    match tokio::time::timeout_at(deadline, work).await {
        Err(_) => unavailable(format!(
            "the computation did not finish within the server's time limit of {} s per request; try a smaller scenario",
            limit.as_secs_f64()
        )),
        Ok(Err(join)) => ApiError {
            status: StatusCode::INTERNAL_SERVER_ERROR,
            error: format!("the computation failed: {join}"),
            option: None,
            cap: None,
        }
        .into_response(),
        Ok(Ok(Err(e))) => e.into_response(),
        Ok(Ok(Ok((text, ctype)))) => ([(header::CONTENT_TYPE, ctype)], text).into_response(),
    }
}

/// `GET /api/caps`: the interactive caps, the body limit and the time limit.
pub async fn caps(State(st): State<AppState>) -> Response {
    let caps: Vec<Value> = CAPS
        .iter()
        .map(|c| json!({"command": c.command, "option": c.option, "max": c.max, "why": c.why}))
        .collect();
    axum::Json(json!({
        "caps": caps,
        "max_body_bytes": crate::MAX_BODY_BYTES,
        "timeout_seconds": st.limits.timeout.as_secs_f64(),
        "max_concurrent": st.limits.max_concurrent,
    }))
    .into_response()
}
