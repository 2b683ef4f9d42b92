//! The layouts shipped in `networks/`, built into the library so that a program runs on them
//! from any directory (and after `cargo install`), addressed by name.

/// (name, TOML text) of every shipped layout.
pub const SHIPPED: [(&str, &str); 4] = [
    ("lab", include_str!("../../../networks/lab.toml")),
    ("long_pipe", include_str!("../../../networks/long_pipe.toml")),
    ("paper_example", include_str!("../../../networks/paper_example.toml")),
    ("street", include_str!("../../../networks/street.toml")),
];

/// The text of the shipped layout `name`.
pub fn text(name: &str) -> Option<&'static str> {
    SHIPPED.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}

/// The names of the shipped layouts.
pub fn names() -> Vec<&'static str> {
    SHIPPED.iter().map(|(n, _)| *n).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every file in networks/ is built in, byte for byte, and loads.
    #[test]
    fn every_shipped_layout_is_built_in_and_loads() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../networks");
        let mut on_disk: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .flatten()
            .filter_map(|e| e.file_name().to_str().and_then(|n| n.strip_suffix(".toml")).map(String::from))
            .collect();
        on_disk.sort();
        assert_eq!(on_disk, names());
        for (name, t) in SHIPPED {
            assert_eq!(std::fs::read_to_string(format!("{dir}/{name}.toml")).unwrap(), t);
            let layout: crate::network::layout::Layout = toml::from_str(t).unwrap();
            crate::network::Network::from_layout(layout, name, std::path::Path::new(dir)).unwrap();
        }
    }
}
