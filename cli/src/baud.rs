//! `--baud`, read once: a comma-separated list of rates or `all`, then
//! given to each command as the type it takes — one rate for the commands
//! that open the bus at the arm's baud, the list for `scan` and `setup`,
//! which look for servos at several (each family at the rates it has).

use armctl::servo::Protocol;
use std::fmt::Write as _;

/// What `--baud` said.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum Bauds {
    /// `all`: every rate of the family scanned.
    All,
    /// These rates, in the order given.
    List(Vec<u32>),
}

/// A family's rates, as a message lists them.
pub(crate) fn rates_text(protocol: Protocol) -> String {
    let mut rates = protocol.bauds().to_vec();
    rates.sort_unstable();
    let mut text = String::new();
    for (i, b) in rates.iter().enumerate() {
        let _ = write!(text, "{}{b}", if i == 0 { "" } else { ", " });
    }
    text
}

/// Whether any family has `baud`.
/// `dynamixel` as a sentence names it: `Dynamixel`.
fn capitalised(name: &str) -> String {
    let mut c = name.chars();
    c.next()
        .map(|f| f.to_uppercase().chain(c).collect())
        .unwrap_or_default()
}

fn any_family_has(baud: u32) -> bool {
    Protocol::ALL.iter().any(|p| p.bauds().contains(&baud))
}

impl std::str::FromStr for Bauds {
    type Err = String;

    fn from_str(text: &str) -> Result<Bauds, String> {
        if text.trim() == "all" {
            return Ok(Bauds::All);
        }
        text.split(',')
            .map(|b| match b.trim().parse::<u32>() {
                Ok(v) if any_family_has(v) => Ok(v),
                _ => Err(format!(
                    "--baud: `{}` is not a servo baud rate ({})",
                    b.trim(),
                    Protocol::ALL
                        .iter()
                        .map(|&p| format!("{}: {}", capitalised(p.name()), rates_text(p)))
                        .collect::<Vec<_>>()
                        .join("; ")
                )),
            })
            .collect::<Result<Vec<u32>, String>>()
            .map(Bauds::List)
    }
}

impl Bauds {
    /// The one rate a command that opens the bus takes.
    pub(crate) fn one(&self, command: &str) -> Result<u32, String> {
        match self {
            Bauds::List(list) if list.len() == 1 => Ok(list[0]),
            _ => Err(format!(
                "--baud: `{command}` takes one baud rate; a list or `all` is for `scan`, `setup` and `panel --setup`"
            )),
        }
    }

    /// Refuses a listed rate that none of `families` has (it would be
    /// passed over unsaid, and a family left with no rate scanned at none).
    pub(crate) fn check_for(&self, families: &[Protocol]) -> Result<(), String> {
        let Bauds::List(list) = self else {
            return Ok(());
        };
        armctl::servo::sweep::check_rates(list, families)
            .map_err(|e| format!("--baud: {e}; nothing was sent"))
    }

    /// The rates to try for `protocol`'s servos, in order: all of its own,
    /// or those of the list it has.
    pub(crate) fn rates(&self, protocol: Protocol) -> Vec<u32> {
        match self {
            Bauds::All => protocol.bauds().to_vec(),
            Bauds::List(list) => list
                .iter()
                .copied()
                .filter(|b| protocol.bauds().contains(b))
                .collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lists_all_and_bad_rates() {
        assert_eq!(
            "57600, 1000000".parse(),
            Ok(Bauds::List(vec![57_600, 1_000_000]))
        );
        let all = "all".parse::<Bauds>();
        assert_eq!(
            all.as_ref().map(|b| b.rates(Protocol::Dynamixel).len()),
            Ok(8)
        );
        assert_eq!(
            all.map(|b| b.rates(Protocol::Feetech)),
            Ok(vec![
                1_000_000, 500_000, 250_000, 128_000, 115_200, 76_800, 57_600, 38_400
            ])
        );
        // A list keeps, per family, the rates that family has.
        let list = "500000,57600,1000000".parse::<Bauds>();
        assert_eq!(
            list.as_ref().map(|b| b.rates(Protocol::Dynamixel)),
            Ok(vec![57_600, 1_000_000])
        );
        assert_eq!(
            list.map(|b| b.rates(Protocol::Feetech)),
            Ok(vec![500_000, 57_600, 1_000_000])
        );
        let bad = "57600,12".parse::<Bauds>().err().unwrap_or_default();
        assert!(
            bad.contains("`12` is not a servo baud rate (Dynamixel: 9600, 57600"),
            "{bad}"
        );
        assert!("fast".parse::<Bauds>().is_err());
        assert_eq!(Bauds::List(vec![57_600]).one("status"), Ok(57_600));
        assert!(Bauds::All
            .one("status")
            .is_err_and(|e| e.contains("`status` takes one")));
    }
}
