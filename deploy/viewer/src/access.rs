//! Who may use the viewer: whoever holds the random token in the printed URL, through a `Host`
//! that names an address (not a domain name a DNS-rebinding page could point here), from the
//! viewer's own origin. The viewer is plain HTTP, so in a secure swarm it also listens on
//! loopback only (reach it through an SSH tunnel).

use axum::http::{HeaderMap, StatusCode};
use axum::response::{IntoResponse, Response};

/// The query parameter (and `x-swarm-token` header) that carries the token.
pub const TOKEN_PARAM: &str = "token";

/// A fresh 128-bit token, hex.
pub fn new_token() -> anyhow::Result<String> {
    use std::io::Read as _;
    let mut bytes = [0u8; 16];
    std::fs::File::open("/dev/urandom")
        .and_then(|mut f| f.read_exact(&mut bytes))
        .map_err(|e| anyhow::anyhow!("no randomness for the viewer's token: {e}"))?;
    Ok(bytes.iter().map(|b| format!("{b:02x}")).collect())
}

/// What the viewer demands of where it listens and of each request.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Policy {
    /// Listen on loopback only (a secure swarm: the viewer speaks plain HTTP).
    pub loopback_only: bool,
    /// Check every request's token, `Host` and `Origin`. Off only in the attacks' `open-viewer`
    /// sabotage, which shows what these checks hold off.
    pub check_requests: bool,
}

impl Policy {
    /// The viewer of a swarm, secure or not: every request checked.
    pub fn of(secure: bool) -> Policy {
        Policy {
            loopback_only: secure,
            check_requests: true,
        }
    }
}

/// Whether the viewer may listen on `addr`: under `loopback_only` (a secure swarm) only on
/// loopback, since it speaks plain HTTP.
pub fn check_addr(addr: std::net::SocketAddr, loopback_only: bool) -> anyhow::Result<()> {
    anyhow::ensure!(
        !loopback_only || addr.ip().is_loopback(),
        "refusing to serve the viewer on {addr} in a secure swarm: it is plain HTTP, so it \
         listens on loopback only (--viewer 127.0.0.1:PORT; from elsewhere, an SSH tunnel)"
    );
    Ok(())
}

/// Equal in constant time (the token's bytes do not leak through timing).
fn same(a: &str, b: &str) -> bool {
    a.len() == b.len() && a.bytes().zip(b.bytes()).fold(0u8, |d, (x, y)| d | (x ^ y)) == 0
}

/// The host part of a `Host` header (`127.0.0.1:8080`, `[::1]:8080`, `localhost`).
fn host_name(host: &str) -> &str {
    if let Some(rest) = host.strip_prefix('[') {
        return rest.split(']').next().unwrap_or(rest);
    }
    host.rsplit_once(':').map_or(host, |(h, _)| h)
}

/// Whether `host` names this machine by address (or `localhost`): a domain name would be what a
/// DNS-rebinding page sends.
fn host_allowed(host: &str) -> bool {
    let name = host_name(host);
    name.eq_ignore_ascii_case("localhost") || name.parse::<std::net::IpAddr>().is_ok()
}

/// The request is allowed, or the response that refuses it.
pub fn check(headers: &HeaderMap, query_token: Option<&str>, token: &str) -> Result<(), Response> {
    let refuse = |code: StatusCode, why: &str| Err((code, why.to_string()).into_response());
    let header = |name: &str| headers.get(name).and_then(|v| v.to_str().ok());
    let host = header("host").unwrap_or("");
    if !host_allowed(host) {
        return refuse(
            StatusCode::FORBIDDEN,
            "the viewer answers only to an address (e.g. http://127.0.0.1:PORT), not a host name",
        );
    }
    if let Some(origin) = header("origin") {
        if origin != format!("http://{host}") {
            return refuse(
                StatusCode::FORBIDDEN,
                "requests from other pages are refused",
            );
        }
    }
    let given = query_token
        .or_else(|| header("x-swarm-token"))
        .unwrap_or("");
    if !same(given, token) {
        return refuse(
            StatusCode::UNAUTHORIZED,
            "open the viewer's address as `swarm` printed it: it carries a token (?token=...)",
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn headers(pairs: &[(&'static str, &str)]) -> HeaderMap {
        let mut h = HeaderMap::new();
        for (k, v) in pairs {
            h.insert(*k, v.parse().unwrap());
        }
        h
    }

    #[test]
    fn token_host_and_origin() {
        let t = "00ff";
        let local = [("host", "127.0.0.1:8080")];
        assert!(check(&headers(&local), Some(t), t).is_ok());
        assert!(check(&headers(&[("host", "[::1]:8080")]), Some(t), t).is_ok());
        assert!(check(&headers(&[("host", "localhost:1")]), Some(t), t).is_ok());
        let with_header = [("host", "127.0.0.1:8080"), ("x-swarm-token", "00ff")];
        assert!(check(&headers(&with_header), None, t).is_ok());
        // No token, a wrong one, a rebinding page's host, another page's origin.
        assert!(check(&headers(&local), None, t).is_err());
        assert!(check(&headers(&local), Some("00fe"), t).is_err());
        assert!(check(&headers(&[("host", "attacker.example:8080")]), Some(t), t).is_err());
        let foreign = [
            ("host", "127.0.0.1:8080"),
            ("origin", "http://attacker.example"),
        ];
        assert!(check(&headers(&foreign), Some(t), t).is_err());
        let own = [
            ("host", "127.0.0.1:8080"),
            ("origin", "http://127.0.0.1:8080"),
        ];
        assert!(check(&headers(&own), Some(t), t).is_ok());
    }

    #[test]
    fn a_secure_swarm_keeps_the_viewer_on_loopback() {
        assert!(check_addr("0.0.0.0:1".parse().unwrap(), true).is_err());
        assert!(check_addr("127.0.0.1:1".parse().unwrap(), true).is_ok());
        assert!(check_addr("0.0.0.0:1".parse().unwrap(), false).is_ok());
        assert_eq!(new_token().unwrap().len(), 32);
    }
}
