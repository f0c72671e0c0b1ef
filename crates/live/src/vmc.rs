//! The VMC protocol out: OSC over UDP, as VSeeFace, VMagicMirror, Warudo and other VTuber apps
//! receive it. Per frame, one `/VMC/Ext/Blend/Val` message (`s` name, `f` value) for each mapped
//! shape, then `/VMC/Ext/Blend/Apply`, each in a datagram of its own. The OSC encoding is the
//! `rosc` crate's.

use super::{LiveError, Sink};
use kuchipaku_analysis::stream::FrameWeights;
use kuchipaku_analysis::track::default_shapes;
use rosc::{OscMessage, OscPacket, OscType};
use std::net::{SocketAddr, ToSocketAddrs, UdpSocket};
use std::path::Path;

/// The address of each shape's value.
pub const BLEND_VAL: &str = "/VMC/Ext/Blend/Val";
/// Sent after each frame's values: the receiver applies them together.
pub const BLEND_APPLY: &str = "/VMC/Ext/Blend/Apply";

/// Which of kuchipaku's shapes (`a i u e o m_b_p`) go out under which expression name.
#[derive(Debug, Clone, PartialEq)]
pub struct VmcMapping {
    /// (index into `a i u e o m_b_p`, name), in sending order.
    pairs: Vec<(usize, String)>,
}

impl VmcMapping {
    /// VRM 1.0's preset expressions `aa ih ou ee oh` (closed lips are all five at 0).
    pub fn vrm1() -> Self {
        Self::of(&["aa", "ih", "ou", "ee", "oh"])
    }

    /// VRM 0.x's blend shape presets `A I U E O`.
    pub fn vrm0() -> Self {
        Self::of(&["A", "I", "U", "E", "O"])
    }

    fn of(names: &[&str; 5]) -> Self {
        Self {
            pairs: names
                .iter()
                .enumerate()
                .map(|(i, n)| (i, (*n).to_owned()))
                .collect(),
        }
    }

    /// A mapping file: a JSON object from kuchipaku's shape names to the receiver's, e.g.
    /// `{"a": "aa", "i": "ih", "u": "ou", "e": "ee", "o": "oh", "m_b_p": "mouthClose"}`.
    /// Shapes left out are not sent.
    pub fn load(path: &Path) -> Result<Self, LiveError> {
        let err = |message: String| LiveError::Mapping {
            path: path.to_owned(),
            message,
        };
        let text = std::fs::read_to_string(path).map_err(|e| err(e.to_string()))?;
        let map: serde_json::Map<String, serde_json::Value> =
            serde_json::from_str(&text).map_err(|e| err(format!("not a JSON object: {e}")))?;
        let shapes = default_shapes();
        let mut pairs = Vec::new();
        for (shape, name) in map {
            let Some(i) = shapes.iter().position(|s| *s == shape) else {
                return Err(err(format!(
                    "unknown shape `{shape}` (kuchipaku's shapes are {})",
                    shapes.join(" ")
                )));
            };
            let Some(name) = name.as_str().filter(|n| !n.is_empty()) else {
                return Err(err(format!(
                    "`{shape}` must map to an expression name (a non-empty string)"
                )));
            };
            pairs.push((i, name.to_owned()));
        }
        if pairs.is_empty() {
            return Err(err("maps no shape".into()));
        }
        pairs.sort_by_key(|p| p.0);
        Ok(Self { pairs })
    }

    /// The expression names, in sending order.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.pairs.iter().map(|p| p.1.as_str())
    }
}

/// Sends frames to one VMC receiver.
pub struct VmcSender {
    socket: UdpSocket,
    target: String,
    mapping: VmcMapping,
}

impl VmcSender {
    /// Resolves `target` (`HOST:PORT`) and sends from `bind` (`ADDR:PORT`; `None`: any free
    /// port).
    pub fn connect(
        target: &str,
        bind: Option<&str>,
        mapping: VmcMapping,
    ) -> Result<Self, LiveError> {
        let addr = resolve(target)?;
        let bind = bind.map_or_else(
            || {
                if addr.is_ipv4() {
                    "0.0.0.0:0".to_owned()
                } else {
                    "[::]:0".to_owned()
                }
            },
            str::to_owned,
        );
        let socket = UdpSocket::bind(&bind).map_err(|source| LiveError::VmcBind {
            bind: bind.clone(),
            source,
        })?;
        socket.connect(addr).map_err(|source| LiveError::VmcSend {
            target: target.to_owned(),
            refused: false,
            source,
        })?;
        Ok(Self {
            socket,
            target: target.to_owned(),
            mapping,
        })
    }

    fn send(&self, packet: &OscPacket) -> Result<(), LiveError> {
        let bytes = rosc::encoder::encode(packet).map_err(|e| LiveError::VmcSend {
            target: self.target.clone(),
            refused: false,
            source: std::io::Error::other(e.to_string()),
        })?;
        self.socket
            .send(&bytes)
            .map(drop)
            .map_err(|source| LiveError::VmcSend {
                target: self.target.clone(),
                refused: source.kind() == std::io::ErrorKind::ConnectionRefused,
                source,
            })
    }
}

/// The OSC packets of one frame: a value per mapped shape, then Apply.
pub fn frame_packets(mapping: &VmcMapping, weights: &[f32; 6]) -> Vec<OscPacket> {
    let mut out: Vec<OscPacket> = mapping
        .pairs
        .iter()
        .map(|(i, name)| {
            OscPacket::Message(OscMessage {
                addr: BLEND_VAL.to_owned(),
                args: vec![OscType::String(name.clone()), OscType::Float(weights[*i])],
            })
        })
        .collect();
    out.push(OscPacket::Message(OscMessage {
        addr: BLEND_APPLY.to_owned(),
        args: Vec::new(),
    }));
    out
}

impl Sink for VmcSender {
    fn frame(&mut self, frame: &FrameWeights, _heard_s: f64) -> Result<(), LiveError> {
        for p in frame_packets(&self.mapping, &frame.weights) {
            self.send(&p)?;
        }
        Ok(())
    }
}

fn resolve(target: &str) -> Result<SocketAddr, LiveError> {
    let err = |message: String| LiveError::VmcTarget {
        target: target.to_owned(),
        message,
    };
    if target
        .rsplit_once(':')
        .is_none_or(|(h, p)| h.is_empty() || p.parse::<u16>().is_err())
    {
        return Err(err("not HOST:PORT (e.g. 127.0.0.1:39539)".into()));
    }
    let mut addrs = target
        .to_socket_addrs()
        .map_err(|e| err(format!("the host does not resolve ({e})")))?;
    addrs
        .next()
        .ok_or_else(|| err("the host does not resolve (no address)".into()))
}
