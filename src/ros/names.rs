//! Name resolution as rcl does it: relative names in the node's namespace, `~` for the node's
//! private namespace, then remapping. Every name handed to ros2-client is absolute.

use super::args::Remap;

/// Why a name is invalid.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("invalid ROS name '{0}': use letters, digits and underscores between single slashes")]
pub struct NameError(pub String);

/// Resolves topic and service names for one node.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Resolver {
    namespace: String,
    node_name: String,
    remaps: Vec<(String, String)>,
}

fn valid_tokens(name: &str) -> bool {
    let body = name.strip_prefix('/').unwrap_or(name);
    body.is_empty()
        || body.split('/').all(|t| {
            !t.is_empty()
                && t.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
                && !t.starts_with(|c: char| c.is_ascii_digit())
                && !t.contains("__")
        })
}

impl Resolver {
    /// A resolver for node `node_name` in `namespace`, with the rules that apply to it.
    pub fn new(namespace: &str, node_name: &str, remaps: &[Remap]) -> Result<Resolver, NameError> {
        let ns = if namespace.starts_with('/') {
            namespace.trim_end_matches('/').to_string()
        } else {
            format!("/{}", namespace.trim_end_matches('/'))
        };
        let ns = if ns.is_empty() { "/".to_string() } else { ns };
        if !valid_tokens(&ns) {
            return Err(NameError(namespace.to_string()));
        }
        if node_name.is_empty() || node_name.contains('/') || !valid_tokens(node_name) {
            return Err(NameError(node_name.to_string()));
        }
        let mut r = Resolver {
            namespace: ns,
            node_name: node_name.to_string(),
            remaps: Vec::new(),
        };
        for rule in remaps {
            if rule.node.as_deref().is_some_and(|n| n != node_name) {
                continue;
            }
            let from = r.expand(&rule.from)?;
            let to = r.expand(&rule.to)?;
            r.remaps.push((from, to));
        }
        Ok(r)
    }

    /// The node's namespace (absolute, `/` for the root).
    pub fn namespace(&self) -> &str {
        &self.namespace
    }

    /// The node's name.
    pub fn node_name(&self) -> &str {
        &self.node_name
    }

    fn expand(&self, name: &str) -> Result<String, NameError> {
        let join = |prefix: &str, rest: &str| {
            if prefix == "/" {
                format!("/{rest}")
            } else {
                format!("{prefix}/{rest}")
            }
        };
        let abs = if let Some(rest) = name.strip_prefix("~/") {
            join(&join(&self.namespace, &self.node_name), rest)
        } else if name.starts_with('/') {
            name.to_string()
        } else {
            join(&self.namespace, name)
        };
        if abs.len() < 2 || abs.ends_with('/') || !valid_tokens(&abs) {
            return Err(NameError(name.to_string()));
        }
        Ok(abs)
    }

    /// The absolute, remapped form of `name`.
    pub fn resolve(&self, name: &str) -> Result<String, NameError> {
        let abs = self.expand(name)?;
        Ok(self
            .remaps
            .iter()
            .find(|(from, _)| *from == abs)
            .map_or(abs, |(_, to)| to.clone()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rule(from: &str, to: &str) -> Remap {
        Remap {
            node: None,
            from: from.into(),
            to: to.into(),
        }
    }

    #[test]
    fn relative_names_go_into_the_namespace_and_absolute_ones_do_not() {
        let root = Resolver::new("/", "tql_planner", &[]).unwrap();
        assert_eq!(root.resolve("map").unwrap(), "/map");
        assert_eq!(root.resolve("/tf").unwrap(), "/tf");
        assert_eq!(root.resolve("~/status").unwrap(), "/tql_planner/status");
        let ns = Resolver::new("/robot1", "tql_planner", &[]).unwrap();
        assert_eq!(ns.resolve("map").unwrap(), "/robot1/map");
        assert_eq!(ns.resolve("/tf").unwrap(), "/tf");
        assert_eq!(
            Resolver::new("robot1/", "n", &[]).unwrap().namespace(),
            "/robot1"
        );
    }

    #[test]
    fn remaps_apply_after_resolution() {
        let r = Resolver::new(
            "/robot1",
            "tql_planner",
            &[rule("map", "/global_map"), rule("/tf", "tf")],
        )
        .unwrap();
        assert_eq!(r.resolve("map").unwrap(), "/global_map");
        assert_eq!(r.resolve("/robot1/map").unwrap(), "/global_map");
        assert_eq!(r.resolve("/tf").unwrap(), "/robot1/tf");
        let other = Remap {
            node: Some("someone_else".into()),
            ..rule("plan", "x")
        };
        let r = Resolver::new("/", "tql_planner", &[other]).unwrap();
        assert_eq!(r.resolve("plan").unwrap(), "/plan");
    }

    #[test]
    fn invalid_names_are_refused() {
        assert!(Resolver::new("/bad ns", "n", &[]).is_err());
        assert!(Resolver::new("/", "a/b", &[]).is_err());
        let r = Resolver::new("/", "n", &[]).unwrap();
        assert!(r.resolve("a//b").is_err());
        assert!(r.resolve("9lives").is_err());
    }
}
