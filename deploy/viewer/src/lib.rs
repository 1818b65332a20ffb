//! The live viewer: a web page served by `swarm run` / `swarm up` (axum), fed from Zenoh
//! subscriptions. The server folds every message into [`live::LiveState`] and publishes a
//! snapshot at most 5 times a second to each page over Server-Sent Events, so a fast swarm
//! never floods a browser (updates are coalesced: a slow page just gets the latest).
//!
//! It only reads the swarm (its control goes through the world's `control` key); it starts no
//! process. Every route wants the random token of the printed URL and an address as `Host`
//! ([`access`]).

pub mod access;
mod args;
pub mod live;

pub use args::ViewerArgs;

use axum::extract::{Query, State};
use axum::http::HeaderMap;
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{Html, IntoResponse};
use axum::routing::{get, post};
use axum::{Json, Router};
use live::LiveState;
use protocol::{
    Belief, Clock, FloorPlan, Gossip, KeySpace, MoveEvent, PoseReport, TruthPeople, WorldControl,
};
use serde::{Deserialize, Serialize};
use std::net::SocketAddr;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use swarm_zenoh::{subscribe, InputStats};
use tokio::sync::watch;
use tokio_stream::wrappers::WatchStream;
use tokio_stream::StreamExt;

const PAGE: &str = include_str!("page.html");
/// Snapshots per second at most, whatever the swarm's message rate.
const SNAPSHOT_HZ: u64 = 5;

#[derive(Clone)]
struct App {
    snapshots: watch::Receiver<Arc<String>>,
    plan: Arc<String>,
    session: zenoh::Session,
    keys: KeySpace,
    token: Arc<String>,
    check_requests: bool,
}

/// The query string of every request: the token.
#[derive(Deserialize)]
struct Token {
    token: Option<String>,
}

impl App {
    fn allow(&self, headers: &HeaderMap, q: &Token) -> Result<(), axum::response::Response> {
        if !self.check_requests {
            return Ok(());
        }
        access::check(headers, q.token.as_deref(), &self.token)
    }
}

/// The running viewer; dropping it stops the server and the subscriptions.
pub struct Viewer {
    pub addr: SocketAddr,
    /// The address to open, with its token.
    pub url: String,
    tasks: Vec<tokio::task::JoinHandle<()>>,
    _subscribers: Vec<zenoh::pubsub::Subscriber<()>>,
}

impl Drop for Viewer {
    fn drop(&mut self) {
        for t in &self.tasks {
            t.abort();
        }
    }
}

#[derive(Serialize)]
struct PlanView {
    name: String,
    locations: Vec<LocationView>,
    walls: Vec<[f64; 4]>,
    doors: Vec<[f64; 4]>,
    bounds: [f64; 4],
}

#[derive(Serialize)]
struct LocationView {
    name: String,
    room: bool,
    polygon: Vec<[f64; 2]>,
}

fn plan_json(plan: &FloorPlan) -> String {
    let seg = |s: &protocol::Segment| [s.a.x, s.a.y, s.b.x, s.b.y];
    let (lo, hi) = plan.bounds();
    let view = PlanView {
        name: plan.name.clone(),
        locations: plan
            .locations
            .iter()
            .map(|l| LocationView {
                name: l.name.clone(),
                room: plan.is_room(l.id),
                polygon: l.polygon.iter().map(|p| [p.x, p.y]).collect(),
            })
            .collect(),
        walls: plan.walls.iter().map(seg).collect(),
        doors: plan.doors.iter().map(|d| seg(&d.segment)).collect(),
        bounds: [lo.x, lo.y, hi.x, hi.y],
    };
    serde_json::to_string(&view).unwrap_or_else(|_| "{}".into())
}

/// Binds `addr` (a clear error if it is taken; beyond loopback refused when the policy says
/// loopback only), subscribes on `session`, serves until dropped.
pub async fn start(
    addr: SocketAddr,
    policy: access::Policy,
    session: zenoh::Session,
    keys: KeySpace,
    plan: Arc<FloorPlan>,
    robots: usize,
    range: f64,
) -> anyhow::Result<Viewer> {
    access::check_addr(addr, policy.loopback_only)?;
    let token = access::new_token()?;
    let listener = tokio::net::TcpListener::bind(addr).await.map_err(|e| {
        anyhow::anyhow!("the viewer cannot listen on {addr}: {e} (choose another with --viewer ADDR, or --no-viewer)")
    })?;
    let addr = listener.local_addr()?;
    let live = Arc::new(Mutex::new(LiveState::new(plan.clone(), robots, range)));
    let input = Arc::new(InputStats::default());
    let mut subscribers = Vec::new();
    macro_rules! feed {
        ($key:expr, |$s:ident, $m:ident: $ty:ty| $body:expr) => {{
            let live = live.clone();
            subscribers.push(
                subscribe(&session, $key, &input, move |$m: $ty| {
                    let mut $s = live.lock().unwrap_or_else(|p| p.into_inner());
                    $body;
                })
                .await?,
            );
        }};
    }
    feed!(keys.clock(), |s, m: Clock| s.clock(m));
    feed!(keys.all_poses(), |s, m: PoseReport| s.pose(m));
    feed!(keys.all_beliefs(), |s, m: Belief| s.belief(m));
    feed!(keys.all_gossip(), |s, m: Gossip| s
        .gossip(&m, Instant::now()));
    feed!(keys.truth_people(), |s, m: TruthPeople| s.truth(m));
    feed!(keys.truth_events(), |s, m: MoveEvent| s.moved(m));

    let (tx, rx) = watch::channel(Arc::new(String::from("{}")));
    let ticker = {
        let live = live.clone();
        tokio::spawn(async move {
            let mut tick = tokio::time::interval(Duration::from_millis(1000 / SNAPSHOT_HZ));
            loop {
                tick.tick().await;
                let snap = live
                    .lock()
                    .unwrap_or_else(|p| p.into_inner())
                    .snapshot(Instant::now());
                if let Ok(json) = serde_json::to_string(&snap) {
                    if tx.send(Arc::new(json)).is_err() {
                        return;
                    }
                }
            }
        })
    };
    let app = App {
        snapshots: rx,
        plan: Arc::new(plan_json(&plan)),
        session,
        keys,
        token: Arc::new(token.clone()),
        check_requests: policy.check_requests,
    };
    let router = Router::new()
        .route("/", get(page_route))
        .route("/plan", get(plan_route))
        .route("/state", get(state_route))
        .route("/events", get(events_route))
        .route("/control", post(control_route))
        .with_state(app);
    let server = tokio::spawn(async move {
        if let Err(e) = axum::serve(listener, router).await {
            tracing::error!(error = %e, "viewer server stopped");
        }
    });
    let url = format!("http://{addr}/?{}={token}", access::TOKEN_PARAM);
    tracing::info!(%url, "viewer");
    Ok(Viewer {
        addr,
        url,
        tasks: vec![ticker, server],
        _subscribers: subscribers,
    })
}

async fn page_route(State(app): State<App>, h: HeaderMap, q: Query<Token>) -> impl IntoResponse {
    if let Err(refused) = app.allow(&h, &q) {
        return refused;
    }
    Html(PAGE).into_response()
}

async fn plan_route(State(app): State<App>, h: HeaderMap, q: Query<Token>) -> impl IntoResponse {
    if let Err(refused) = app.allow(&h, &q) {
        return refused;
    }
    let json = app.plan.as_ref().clone();
    ([("content-type", "application/json")], json).into_response()
}

async fn state_route(State(app): State<App>, h: HeaderMap, q: Query<Token>) -> impl IntoResponse {
    if let Err(refused) = app.allow(&h, &q) {
        return refused;
    }
    let json = app.snapshots.borrow().as_ref().clone();
    ([("content-type", "application/json")], json).into_response()
}

async fn events_route(State(app): State<App>, h: HeaderMap, q: Query<Token>) -> impl IntoResponse {
    if let Err(refused) = app.allow(&h, &q) {
        return refused;
    }
    let stream = WatchStream::new(app.snapshots)
        .map(|json| Ok::<_, std::convert::Infallible>(Event::default().data(json.as_str())));
    Sse::new(stream)
        .keep_alive(KeepAlive::default())
        .into_response()
}

#[derive(Deserialize)]
struct ControlRequest {
    paused: bool,
    speed: Option<f64>,
}

async fn control_route(
    State(app): State<App>,
    h: HeaderMap,
    q: Query<Token>,
    Json(c): Json<ControlRequest>,
) -> impl IntoResponse {
    if let Err(refused) = app.allow(&h, &q) {
        return refused;
    }
    if let Some(s) = c.speed {
        if !(s.is_finite() && (0.01..=10_000.0).contains(&s)) {
            return (
                axum::http::StatusCode::BAD_REQUEST,
                "speed must be within [0.01, 10000]",
            )
                .into_response();
        }
    }
    let msg = WorldControl {
        paused: c.paused,
        speed: c.speed,
    };
    match swarm_zenoh::put_reliable(&app.session, &app.keys.control(), &msg).await {
        Ok(()) => (axum::http::StatusCode::OK, "ok").into_response(),
        Err(e) => (axum::http::StatusCode::BAD_GATEWAY, format!("{e}")).into_response(),
    }
}
