//! A scan of a port: each family asked in its own protocol at each of its
//! rates, every servo there found by the family's strategy (a broadcast
//! ping where the family has one, else one id at a time), with what it
//! says it is. `armctl scan`, the panel and Python's `armctl.scan` are
//! shells on it.

use super::backend_error::BackendError;
use super::bus::ServoBus;
use super::family_bus::{FamilyBus, Protocol};
use super::scan::{broadcast, by_id};
use super::ServoModel;
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};

/// One servo found.
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FoundServo {
    /// Its family.
    pub family: Protocol,
    /// The rate it answered at.
    pub baud: u32,
    /// Its id.
    pub id: u8,
    /// The model number it reported.
    pub model_number: u16,
    /// The model's name, where armctl knows it (`model N` else).
    pub model: String,
    /// Its firmware version.
    pub firmware: u8,
}

/// A servo that answered, but whose reply stayed garbled.
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct UnreadableServo {
    /// The family asked.
    pub family: Protocol,
    /// The rate.
    pub baud: u32,
    /// Its id, when it was asked by id (a garbled broadcast reply names no
    /// one).
    pub id: Option<u8>,
    /// Why, after every attempt.
    pub error: String,
}

/// What a sweep found.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Sweep {
    /// Every servo, by family, rate and id (two servos sharing an id are
    /// two entries).
    pub found: Vec<FoundServo>,
    /// Replies that stayed garbled.
    pub unreadable: Vec<UnreadableServo>,
    /// Whether a stop ended it before every rate was asked.
    pub stopped: bool,
}

impl Sweep {
    /// Ids that more than one servo answers to: family, rate, id and how
    /// many.
    pub fn shared_ids(&self) -> Vec<(Protocol, u32, u8, usize)> {
        let mut count: BTreeMap<(Protocol, u32, u8), usize> = BTreeMap::new();
        for f in &self.found {
            *count.entry((f.family, f.baud, f.id)).or_default() += 1;
        }
        count
            .into_iter()
            .filter(|(_, n)| *n > 1)
            .map(|((f, b, id), n)| (f, b, id, n))
            .collect()
    }
}

/// Where a sweep is, for a progress line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SweepStep {
    /// A rate of a family begins; `found` servos so far.
    Baud {
        /// The family.
        family: Protocol,
        /// The rate.
        baud: u32,
        /// Found so far.
        found: usize,
    },
    /// An id is about to be pinged.
    Id {
        /// The family.
        family: Protocol,
        /// The rate.
        baud: u32,
        /// The id.
        id: u8,
        /// Found so far.
        found: usize,
    },
}

/// A scan's question that names no family, or ids no family has.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum AskError {
    /// A family name armctl does not know.
    #[error("`{}` is not {}, or all", crate::text::quoted(.0), Protocol::ALL.map(|p| p.name()).join(", "))]
    Family(String),
    /// Ids that are not `N` or `LOW-HIGH`.
    #[error("`{}` is not an id or a range of ids such as 1-20", crate::text::quoted(.0))]
    Ids(String),
    /// A number too large to be any servo's id.
    #[error("{0} is not a servo id (ids go to 253 at most)")]
    NotAnId(u64),
    /// A range from high to low.
    #[error("the range runs backwards: give it as {low}-{high}")]
    Backwards {
        /// Its lower end.
        low: u8,
        /// Its upper end.
        high: u8,
    },
    /// An id above a family's highest.
    #[error("id {id} is not a {family} servo's (they take 0-{max})")]
    IdTooHigh {
        /// The id.
        id: u8,
        /// The family asked.
        family: Protocol,
        /// Its highest id.
        max: u8,
    },
    /// A rate none of the families asked has.
    #[error("{baud} is not a rate of the {} servos ({})", names_of(.families), rates_of(.families))]
    Rate {
        /// The rate.
        baud: u32,
        /// The families asked.
        families: Vec<Protocol>,
    },
}

/// `dynamixel or feetech`.
fn names_of(families: &[Protocol]) -> String {
    families
        .iter()
        .map(|f| f.name())
        .collect::<Vec<_>>()
        .join(" or ")
}

/// Each family's rates, lowest first; `; ` between families.
fn rates_of(families: &[Protocol]) -> String {
    families
        .iter()
        .map(|f| {
            let mut rates = f.bauds().to_vec();
            rates.sort_unstable();
            rates
                .iter()
                .map(u32::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        })
        .collect::<Vec<_>>()
        .join("; ")
}

/// Refuses a rate of `rates` that none of `families` has: it would be
/// passed over unsaid, and a family left with no rate scanned at none.
pub fn check_rates(rates: &[u32], families: &[Protocol]) -> Result<(), AskError> {
    match rates
        .iter()
        .find(|b| !families.iter().any(|f| f.bauds().contains(b)))
    {
        Some(&baud) => Err(AskError::Rate {
            baud,
            families: families.to_vec(),
        }),
        None => Ok(()),
    }
}

/// The families a scan asks: the config's (`name` absent), every one
/// (`all`), or the one named.
pub fn families_named(name: Option<&str>, config: Protocol) -> Result<Vec<Protocol>, AskError> {
    match name {
        None => Ok(vec![config]),
        Some("all") => Ok(Protocol::ALL.to_vec()),
        Some(name) => Protocol::from_name(name)
            .map(|p| vec![p])
            .ok_or_else(|| AskError::Family(name.into())),
    }
}

/// The ids `text` names (`7` or `1-20`), each one every family of
/// `families` can have.
pub fn ids_named(text: &str, families: &[Protocol]) -> Result<Vec<u8>, AskError> {
    let (a, b) = text.split_once('-').unwrap_or((text, text));
    let id = |part: &str| match part.trim().parse::<u64>() {
        Ok(n) => u8::try_from(n).map_err(|_| AskError::NotAnId(n)),
        Err(_) => Err(AskError::Ids(text.into())),
    };
    let (lo, hi) = (id(a)?, id(b)?);
    if lo > hi {
        return Err(AskError::Backwards { low: hi, high: lo });
    }
    let ids: Vec<u8> = (lo..=hi).collect();
    check_ids(&ids, families)?;
    Ok(ids)
}

/// Refuses an id above the highest of a family in `families`.
pub fn check_ids(ids: &[u8], families: &[Protocol]) -> Result<(), AskError> {
    for &family in families {
        let max = family.max_id();
        if let Some(&id) = ids.iter().find(|&&id| id > max) {
            return Err(AskError::IdTooHigh { id, family, max });
        }
    }
    Ok(())
}

/// The rates a sweep tries for `family`: `asked` when given, else the
/// config's rate where the family has it, else every rate it has.
pub fn rates_for(family: Protocol, asked: Option<&[u32]>, config_baud: u32) -> Vec<u32> {
    match asked {
        Some(r) => r.to_vec(),
        None if family.bauds().contains(&config_baud) => vec![config_baud],
        None => family.bauds().to_vec(),
    }
}

/// Asks each `(family, rates)` of `plan` on `bus`'s port (another family
/// through a second handle in its own protocol): at each rate, every id of
/// `ids` one at a time, or (`None`) the family's own strategy for all ids;
/// each ping tried `attempts` times in all. `progress` hears each step;
/// `stop` (a signal) ends the sweep before the next rate, what was found so
/// far kept ([`Sweep::stopped`]).
pub fn sweep(
    bus: &mut FamilyBus,
    plan: &[(Protocol, Vec<u32>)],
    ids: Option<&[u8]>,
    attempts: u32,
    stop: &AtomicBool,
    mut progress: impl FnMut(SweepStep),
) -> Result<Sweep, BackendError> {
    let mut out = Sweep::default();
    for (family, rates) in plan {
        if out.stopped {
            break;
        }
        let mut other = None;
        if *family != bus.protocol() {
            let second = bus
                .speaking(*family)
                .map_err(|e| BackendError::caused("open", None, super::bus::ErrorKind::Io, e))?;
            other = Some(second);
        }
        let asking = other.as_mut().unwrap_or(&mut *bus);
        for &baud in rates {
            if stop.load(Ordering::Relaxed) {
                out.stopped = true;
                break;
            }
            progress(SweepStep::Baud {
                family: *family,
                baud,
                found: out.found.len(),
            });
            asking.set_baud(baud)?;
            // Replies still on their way from the last rate are not this
            // one's.
            asking.settle()?;
            let before = out.found.len();
            let heard = match ids {
                None => broadcast(asking, attempts)?,
                Some(list) => by_id(asking, list, attempts, |id, here| {
                    progress(SweepStep::Id {
                        family: *family,
                        baud,
                        id,
                        found: before + here,
                    });
                })?,
            };
            for (id, servos) in heard.found {
                for p in servos {
                    out.found.push(FoundServo {
                        family: *family,
                        baud,
                        id,
                        model_number: p.model,
                        model: model_name(p.model),
                        firmware: p.firmware,
                    });
                }
            }
            out.unreadable
                .extend(
                    heard
                        .unreadable
                        .into_iter()
                        .map(|(id, error)| UnreadableServo {
                            family: *family,
                            baud,
                            id,
                            error,
                        }),
                );
        }
    }
    Ok(out)
}

/// A model number's name, where armctl knows the model.
fn model_name(number: u16) -> String {
    ServoModel::ALL
        .iter()
        .find(|m| m.model_number() == number)
        .map_or_else(|| format!("model {number}"), |m| m.name().to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_families_and_ids_a_scan_is_asked_for() {
        let f = Protocol::Feetech;
        assert_eq!(families_named(None, f), Ok(vec![f]));
        assert_eq!(families_named(Some("all"), f), Ok(Protocol::ALL.to_vec()));
        assert_eq!(
            families_named(Some("dynamixel"), f),
            Ok(vec![Protocol::Dynamixel])
        );
        let e = families_named(Some("herkulex"), f)
            .err()
            .map(|e| e.to_string());
        assert_eq!(
            e.as_deref(),
            Some("`herkulex` is not dynamixel, feetech, or all")
        );
        assert_eq!(ids_named("3-5", &[f]), Ok(vec![3, 4, 5]));
        assert_eq!(ids_named(" 7 ", &[f]), Ok(vec![7]));
        assert_eq!(check_rates(&[1_000_000, 128_000], &[f]), Ok(()));
        let e = check_rates(&[128_000], &[Protocol::Dynamixel])
            .err()
            .map(|e| e.to_string());
        assert_eq!(
            e.as_deref(),
            Some("128000 is not a rate of the dynamixel servos (9600, 57600, 115200, 1000000, 2000000, 3000000, 4000000, 4500000)")
        );
        assert_eq!(
            ids_named("9-2", &[f]),
            Err(AskError::Backwards { low: 2, high: 9 })
        );
        assert_eq!(ids_named("1-300", &[f]), Err(AskError::NotAnId(300)));
        assert!(matches!(ids_named("one", &[f]), Err(AskError::Ids(_))));
        // Feetech's ids go to 253, Dynamixel's to 252 (253 is reserved).
        assert_eq!(ids_named("253", &[f]), Ok(vec![253]));
        assert_eq!(
            ids_named("250-253", &Protocol::ALL),
            Err(AskError::IdTooHigh {
                id: 253,
                family: Protocol::Dynamixel,
                max: 252
            })
        );
    }
}
