//! Which implementation of a spatial chain's equations a command runs on, as its `--engine`
//! option ([`armdyn::Engine`]).

/// Which implementation of a spatial chain's equations a command runs on.
#[derive(clap::ValueEnum, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Engine {
    /// The model's equations compiled to native code when the command starts.
    #[default]
    Compiled,
    /// The runtime's hand-written recursive Newton–Euler chain (nothing compiled; slower, the
    /// reference the compiled code is tested against).
    Reference,
}

impl From<Engine> for armdyn::Engine {
    fn from(engine: Engine) -> armdyn::Engine {
        match engine {
            Engine::Compiled => armdyn::Engine::Compiled,
            Engine::Reference => armdyn::Engine::Reference,
        }
    }
}
