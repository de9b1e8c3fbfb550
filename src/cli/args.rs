//! What several subcommands share: value parsers for ranged numbers, `none` limits and
//! choices, and the flag groups for a lander, for the landers a node drives and for how it
//! reaches them.
use clap::builder::{PossibleValuesParser, RangedU64ValueParser, TypedValueParser};
use lander::learn::run_log::Display;
use lander::ros::learner::fleet::{Fleet, Interface};
use lander::sim::config::{GRAVITY, TURBULENCE_POWER, WIND_POWER};
use lander::sim::{LanderConfig, PhysicsProfile};
use lander::spec::{Choice, FloatSpec};

/// A flag that takes a number in `spec`'s range.
pub fn float(spec: &'static FloatSpec) -> impl TypedValueParser<Value = f64> {
    move |s: &str| spec.parse(s)
}

/// A flag that is a number in `spec`'s range, or `none`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limit(pub Option<f64>);

impl std::fmt::Display for Limit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.0 {
            Some(x) => write!(f, "{x}"),
            None => f.write_str("none"),
        }
    }
}

pub fn limit(spec: &'static FloatSpec) -> impl TypedValueParser<Value = Limit> {
    move |s: &str| match s {
        "none" => Ok(Limit(None)),
        _ => spec.parse(s).map(|x| Limit(Some(x))),
    }
}

/// A flag that takes one of `T`'s names.
pub fn choice<T: Choice + Clone + Send + Sync>() -> impl TypedValueParser<Value = T> {
    PossibleValuesParser::new(T::ALL.iter().map(|c| c.flag_name()))
        .try_map(|s| T::from_name(&s).ok_or("not one of the possible values"))
}

/// How a run shows its progress, from `--quiet`.
pub fn display(quiet: bool) -> Display {
    if quiet {
        Display::Quiet
    } else {
        Display::Progress
    }
}

/// A count of at least one.
pub fn count<T: TryFrom<u64> + Clone + Send + Sync + 'static>() -> RangedU64ValueParser<T> {
    RangedU64ValueParser::new().range(1..)
}

/// The lander's options, shared by every command that builds a lander.
#[derive(clap::Args, Clone, Debug)]
pub struct LanderArgs {
    /// Two continuous throttles instead of four discrete actions.
    #[arg(long)]
    pub continuous: bool,
    #[arg(long, default_value_t = GRAVITY.default, allow_negative_numbers = true,
          value_parser = float(&GRAVITY), help = GRAVITY.to_string())]
    pub gravity: f64,
    /// Wind and turbulence, as Gymnasium's enable_wind.
    #[arg(long)]
    pub enable_wind: bool,
    #[arg(long, default_value_t = WIND_POWER.default, value_parser = float(&WIND_POWER),
          help = WIND_POWER.to_string())]
    pub wind_power: f64,
    #[arg(long, default_value_t = TURBULENCE_POWER.default,
          value_parser = float(&TURBULENCE_POWER), help = TURBULENCE_POWER.to_string())]
    pub turbulence_power: f64,
    /// Which solver steps the world: box2d (Box2D 2.3's own step, by hand) or rapier.
    /// (`--physics-profile` is the same: the sim node's parameter is `physics_profile`.)
    #[arg(long, alias = "physics-profile", value_parser = choice::<PhysicsProfile>(),
          default_value = PhysicsProfile::Box2d.flag_name())]
    pub profile: PhysicsProfile,
}

impl LanderArgs {
    pub fn config(&self) -> LanderConfig {
        LanderConfig {
            continuous: self.continuous,
            gravity: self.gravity,
            enable_wind: self.enable_wind,
            wind_power: self.wind_power,
            turbulence_power: self.turbulence_power,
            profile: self.profile,
        }
    }
}

/// Which landers a learner or controller drives.
#[derive(clap::Args, Clone, Debug)]
pub struct LandersArgs {
    /// Namespace of the sim node; with several landers, NAMESPACE_0 .. NAMESPACE_{N-1}.
    /// Repeat it to drive several sim processes (`lander sim --namespace` of each), each
    /// with --landers landers.
    #[arg(long, default_values_t = ["/lander".to_string()])]
    pub namespace: Vec<String>,
    /// How many landers to drive at once in each namespace (one batched forward pass per
    /// step for all of them).
    #[arg(long, default_value_t = 1, value_parser = count::<usize>())]
    pub landers: usize,
    /// This node's name, in the first NAMESPACE (default: the subcommand's own, e.g.
    /// learner).
    #[arg(long)]
    pub node_name: Option<String>,
    #[command(flatten)]
    pub enclave: EnclaveArg,
}

/// The SROS2 enclave of the process (what `--ros-args --enclave` sets).
#[derive(clap::Args, Clone, Debug, Default)]
pub struct EnclaveArg {
    /// With ROS_SECURITY_ENABLE=true: secure the participant with the enclave of this name
    /// in ROS_SECURITY_KEYSTORE (ROS_SECURITY_ENCLAVE_OVERRIDE wins over it; default /).
    #[arg(long)]
    pub enclave: Option<String>,
}

/// How a learner or controller exchanges states and commands with the sims.
#[derive(clap::Args, Clone, Debug)]
pub struct InterfaceArg {
    /// batched: one message of states and one of commands per round, through the sim
    /// process's NAMESPACE/batch topics; per-lander: each lander's own state and thrust
    /// topics; auto: batched if a sim offers it (waits up to 10 s for each sim to show,
    /// then 1.5 s for the batch endpoint of one seen by its landers alone).
    #[arg(long, value_parser = choice::<Interface>(), default_value = Interface::default().flag_name())]
    pub interface: Interface,
}

impl LandersArgs {
    pub fn fleet(&self) -> Fleet {
        Fleet {
            namespaces: self.namespace.clone(),
            landers: self.landers,
        }
    }

    pub fn node_name(&self, default: &str) -> String {
        self.node_name
            .clone()
            .unwrap_or_else(|| default.to_string())
    }
}
