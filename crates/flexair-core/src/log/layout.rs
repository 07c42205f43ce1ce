//! The message layout of a signal topic (log format 2): dotted signal names written as nested
//! JSON objects, so that every signal is one field path (`eta.wing_bend_1` is
//! `{"eta": {"wing_bend_1": value}}`, addressed as `/state.eta.wing_bend_1` in Foxglove).
//!
//! A name is split at its dots into a path of keys; a group (a key with members) holds its
//! members in the order of their first signal, and the groups of a topic come in the order of
//! their first signal, so a topic whose groups are contiguous keeps the signal order. The rule
//! on collisions: within one topic no signal may be named like a group (`eta` next to
//! `eta.x`), no name may appear twice, have an empty part (`a..b`, `.a`, `a.`) or begin with
//! the key `t` (the time); such a topic is refused with an error naming both signals, before
//! the log file is created.
//!
//! The layout is built once per log ([`Layout::new`]): the bytes written before each value
//! (separators, keys, the openings and closings of groups) and after the last one, so a
//! message is written by copying these and formatting the values, without allocating.

use crate::model::Signals;

/// A key of a topic's tree: a signal (its index) or a group of keys.
enum Node {
    Leaf(usize),
    Group(Vec<(String, Node)>),
}

/// The first signal under `node`.
fn first_leaf(node: &Node) -> usize {
    match node {
        Node::Leaf(i) => *i,
        Node::Group(children) => children.first().map_or(0, |(_, n)| first_leaf(n)),
    }
}

/// How the messages of one topic are written.
#[derive(Debug, Clone)]
pub(crate) struct Layout {
    /// Bytes before a value and the value's index in the sample, in message order.
    pub(crate) parts: Vec<(Vec<u8>, usize)>,
    /// Bytes after the last value (closing the open groups and the message).
    pub(crate) tail: Vec<u8>,
    /// The JSON schema of the messages (nested `properties`, units in `description`).
    pub(crate) schema: serde_json::Value,
}

fn key_json(k: &str) -> Vec<u8> {
    serde_json::to_vec(k).unwrap_or_default()
}

impl Layout {
    /// The layout of `signals` on `topic`; the error message names the colliding signals.
    pub(crate) fn new(topic: &str, signals: &Signals) -> Result<Self, String> {
        let names = &signals.signals;
        let mut root: Vec<(String, Node)> = Vec::new();
        for (i, s) in names.iter().enumerate() {
            let parts: Vec<&str> = s.name.split('.').collect();
            if parts.iter().any(|p| p.is_empty()) {
                return Err(format!(
                    "signal `{}` on {topic} has an empty name part; a log writes dotted names \
                     as nested objects, so every part between dots must be non-empty",
                    s.name
                ));
            }
            if parts[0] == "t" {
                return Err(format!(
                    "signal `{}` on {topic} collides with the time key `t` of every message",
                    s.name
                ));
            }
            let mut level = &mut root;
            for (d, part) in parts.iter().enumerate() {
                let last = d + 1 == parts.len();
                let pos = level.iter().position(|(k, _)| k == part);
                let clash = |other: usize, what: &str| {
                    format!(
                        "signals `{}` and `{}` on {topic} collide: {what}; a log writes the \
                         parts of dotted names as nested objects, so no signal may be named \
                         like a group (rename one of them)",
                        names[other].name, s.name
                    )
                };
                match (pos, last) {
                    (None, true) => {
                        level.push(((*part).to_string(), Node::Leaf(i)));
                        break;
                    }
                    (None, false) => {
                        level.push(((*part).to_string(), Node::Group(Vec::new())));
                        let n = level.len() - 1;
                        let Node::Group(g) = &mut level[n].1 else {
                            unreachable!()
                        };
                        level = g;
                    }
                    (Some(p), true) => {
                        let other = first_leaf(&level[p].1);
                        return Err(match level[p].1 {
                            Node::Leaf(_) => clash(other, "the same name twice"),
                            Node::Group(_) => clash(
                                other,
                                &format!(
                                    "`{}` is also the group of `{}`",
                                    s.name, names[other].name
                                ),
                            ),
                        });
                    }
                    (Some(p), false) => match &mut level[p].1 {
                        Node::Leaf(other) => {
                            let other = *other;
                            return Err(clash(
                                other,
                                &format!(
                                    "`{}` is also the group of `{}`",
                                    names[other].name, s.name
                                ),
                            ));
                        }
                        Node::Group(g) => level = g,
                    },
                }
            }
        }
        let mut parts = Vec::with_capacity(names.len());
        let mut pending = Vec::new();
        let props = emit(&root, true, &mut pending, &mut parts, signals);
        pending.push(b'}');
        let mut top = serde_json::Map::new();
        top.insert(
            "t".into(),
            serde_json::json!({"type": "number", "description": "simulation time (s)"}),
        );
        top.extend(props);
        let title = format!("flexair{}", topic.replace('/', "."));
        Ok(Self {
            parts,
            tail: pending,
            schema: serde_json::json!({"title": title, "type": "object", "properties": top}),
        })
    }
}

/// Append the bytes of `entries` to `pending`/`parts` (a comma before every entry when `top`,
/// between entries otherwise) and return their schema properties.
fn emit(
    entries: &[(String, Node)],
    top: bool,
    pending: &mut Vec<u8>,
    parts: &mut Vec<(Vec<u8>, usize)>,
    signals: &Signals,
) -> serde_json::Map<String, serde_json::Value> {
    let mut props = serde_json::Map::new();
    for (j, (key, node)) in entries.iter().enumerate() {
        if top || j > 0 {
            pending.push(b',');
        }
        pending.extend(key_json(key));
        pending.push(b':');
        match node {
            Node::Leaf(i) => {
                parts.push((std::mem::take(pending), *i));
                props.insert(
                    key.clone(),
                    serde_json::json!({
                        "type": ["number", "null"],
                        "description": format!("unit: {}", signals.signals[*i].unit),
                    }),
                );
            }
            Node::Group(children) => {
                pending.push(b'{');
                let inner = emit(children, false, pending, parts, signals);
                pending.push(b'}');
                props.insert(
                    key.clone(),
                    serde_json::json!({"type": "object", "properties": inner}),
                );
            }
        }
    }
    props
}

#[cfg(test)]
mod tests {
    use super::*;

    fn signals(names: &[&str]) -> Signals {
        let mut s = Signals::default();
        for n in names {
            s.push(*n, "m");
        }
        s
    }

    /// The message of `values` (written the way the logger writes it).
    fn message(l: &Layout, values: &[f64]) -> String {
        let mut out = String::from("{\"t\":0");
        for (prefix, i) in &l.parts {
            out.push_str(std::str::from_utf8(prefix).unwrap());
            out.push_str(&values[*i].to_string());
        }
        out.push_str(std::str::from_utf8(&l.tail).unwrap());
        out
    }

    #[test]
    fn groups_are_nested_objects_in_first_appearance_order() {
        let l = Layout::new(
            "/loads",
            &signals(&[
                "a",
                "eta.x",
                "load.r.mx",
                "eta.y",
                "load.r.my",
                "load.s",
                "b",
            ]),
        )
        .unwrap();
        let m = message(&l, &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]);
        assert_eq!(
            m,
            r#"{"t":0,"a":1,"eta":{"x":2,"y":4},"load":{"r":{"mx":3,"my":5},"s":6},"b":7}"#
        );
        let v: serde_json::Value = serde_json::from_str(&m).unwrap();
        assert_eq!(v["load"]["r"]["my"], 5.0);
        let p = &l.schema["properties"];
        assert_eq!(
            p["load"]["properties"]["r"]["properties"]["mx"]["description"],
            "unit: m"
        );
        assert_eq!(l.schema["title"], "flexair.loads");
    }

    #[test]
    fn empty_and_flat_topics() {
        let l = Layout::new("/inputs", &signals(&[])).unwrap();
        assert_eq!(message(&l, &[]), r#"{"t":0}"#);
        let l = Layout::new("/inputs", &signals(&["a", "b"])).unwrap();
        assert_eq!(message(&l, &[1.0, 2.0]), r#"{"t":0,"a":1,"b":2}"#);
    }

    #[test]
    fn collisions_are_refused_naming_both_signals() {
        let cases: [(&[&str], &str); 6] = [
            (
                &["eta", "eta.x"],
                "signals `eta` and `eta.x` on /s collide: `eta` is also the group of `eta.x`",
            ),
            (
                &["eta.x", "eta"],
                "signals `eta.x` and `eta` on /s collide: `eta` is also the group of `eta.x`",
            ),
            (&["a.b.c", "a.b"], "signals `a.b.c` and `a.b` on /s collide"),
            (
                &["a", "a"],
                "signals `a` and `a` on /s collide: the same name twice",
            ),
            (&["a..b"], "signal `a..b` on /s has an empty name part"),
            (
                &["t.x"],
                "signal `t.x` on /s collides with the time key `t`",
            ),
        ];
        for (names, msg) in cases {
            let e = Layout::new("/s", &signals(names)).unwrap_err();
            assert!(e.starts_with(msg), "{names:?}: {e}");
        }
    }
}
