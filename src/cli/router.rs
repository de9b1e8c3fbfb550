//! `lander router`: a Zenoh router, what `ros2 run rmw_zenoh_cpp rmw_zenohd` starts, for
//! nodes run with `RMW_IMPLEMENTATION=rmw_zenoh_cpp` to find each other through.
use anyhow::{Context as _, Result};
use clap::Args;
use lander::ros::graph::rmw::zenoh::session::ZenohEnv;

#[derive(Args)]
pub struct RouterArgs {
    /// Listen here instead of the config's endpoints (repeat for several), e.g.
    /// tcp/0.0.0.0:7447.
    #[arg(long)]
    pub listen: Vec<String>,
    /// Also connect to these routers (another host's), e.g. tcp/10.0.0.2:7447.
    #[arg(long)]
    pub connect: Vec<String>,
}

pub fn run(a: RouterArgs) -> Result<()> {
    let mut env = ZenohEnv::parse(|k| std::env::var(k).ok())?;
    // The flags go on top of the environment's overrides, as the last word.
    let endpoints = |key: &str, list: &[String]| {
        (!list.is_empty()).then(|| format!("{key}={}", serde_json::json!(list)))
    };
    let flags: Vec<String> = [
        endpoints("listen/endpoints", &a.listen),
        endpoints("connect/endpoints", &a.connect),
    ]
    .into_iter()
    .flatten()
    .collect();
    if !flags.is_empty() {
        let mut all: Vec<String> = env.overrides.take().into_iter().collect();
        all.extend(flags);
        env.overrides = Some(all.join(";"));
    }
    let config = env.router_config()?;
    let listen = config.get_json("listen/endpoints").unwrap_or_default();
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(1)
        .enable_all()
        .build()?;
    runtime.block_on(async {
        let router = env.router().await.context("lander router")?;
        eprintln!(
            "Zenoh router {} listening on {listen}; Ctrl-C stops it",
            router.zid()
        );
        super::stop_signal().await;
        router
            .close()
            .await
            .map_err(|e| anyhow::anyhow!("closing the router: {e}"))
    })
}
