//! The built-in suite of `lipmpc navigate` without arguments: the paper20 maps, compiled in
//! from `../shared/scenarios/paper20` so the binary runs anywhere.

use super::run::NavScenario;

/// `(file name, JSON text)` of the paper20 maps.
pub const PAPER20: [(&str, &str); 20] = [
    ("env-01.json", include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/scenarios/paper20/env-01.json"))),
    ("env-02.json", include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/scenarios/paper20/env-02.json"))),
    ("env-03.json", include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/scenarios/paper20/env-03.json"))),
    ("env-04.json", include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/scenarios/paper20/env-04.json"))),
    ("env-05.json", include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/scenarios/paper20/env-05.json"))),
    ("env-06.json", include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/scenarios/paper20/env-06.json"))),
    ("env-07.json", include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/scenarios/paper20/env-07.json"))),
    ("env-08.json", include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/scenarios/paper20/env-08.json"))),
    ("env-09.json", include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/scenarios/paper20/env-09.json"))),
    ("env-10.json", include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/scenarios/paper20/env-10.json"))),
    ("env-11.json", include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/scenarios/paper20/env-11.json"))),
    ("env-12.json", include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/scenarios/paper20/env-12.json"))),
    ("env-13.json", include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/scenarios/paper20/env-13.json"))),
    ("env-14.json", include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/scenarios/paper20/env-14.json"))),
    ("env-15.json", include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/scenarios/paper20/env-15.json"))),
    ("env-16.json", include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/scenarios/paper20/env-16.json"))),
    ("env-17.json", include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/scenarios/paper20/env-17.json"))),
    ("env-18.json", include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/scenarios/paper20/env-18.json"))),
    ("env-19.json", include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/scenarios/paper20/env-19.json"))),
    ("env-20.json", include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/scenarios/paper20/env-20.json"))),
];

/// The paper20 maps, parsed.
pub fn paper20() -> Result<Vec<NavScenario>, String> {
    PAPER20
        .iter()
        .map(|(file, text)| NavScenario::parse(text).map_err(|e| format!("built-in paper20/{file}: {e}")))
        .collect()
}

#[cfg(test)]
mod tests {
    #[test]
    fn paper20_is_built_in() {
        let maps = super::paper20().unwrap();
        assert_eq!(maps.len(), 20);
        assert!(maps.iter().all(|m| m.obstacles.len() == 8 && m.goal == [10.0, 10.0]));
    }
}
