//! `--baud`, read once: a comma-separated list of X-series rates or `all`,
//! then given to each command as the type it takes — one rate for the
//! commands that open the bus at the arm's baud, the list for `scan` and
//! `setup`, which look for servos at several.

use armctl::servo::registers::BAUDS;
use std::fmt::Write as _;

/// What `--baud` said.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum Bauds {
    /// `all`: every X-series rate.
    All,
    /// These rates, in the order given.
    List(Vec<u32>),
}

/// The X-series rates, as a message lists them.
fn rates_text() -> String {
    let mut text = String::new();
    for (i, b) in BAUDS.iter().enumerate() {
        let _ = write!(text, "{}{b}", if i == 0 { "" } else { ", " });
    }
    text
}

impl std::str::FromStr for Bauds {
    type Err = String;

    fn from_str(text: &str) -> Result<Bauds, String> {
        if text.trim() == "all" {
            return Ok(Bauds::All);
        }
        text.split(',')
            .map(|b| match b.trim().parse::<u32>() {
                Ok(v) if BAUDS.contains(&v) => Ok(v),
                _ => Err(format!(
                    "--baud: `{}` is not an X-series baud rate ({})",
                    b.trim(),
                    rates_text()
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
                "--baud: `{command}` takes one baud rate; a list or `all` is for `scan` and `setup`"
            )),
        }
    }

    /// The rates to try, in order.
    pub(crate) fn rates(&self) -> Vec<u32> {
        match self {
            Bauds::All => BAUDS.to_vec(),
            Bauds::List(list) => list.clone(),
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
        assert_eq!("all".parse::<Bauds>().map(|b| b.rates().len()), Ok(8));
        let bad = "57600,12".parse::<Bauds>().err().unwrap_or_default();
        assert!(
            bad.contains("`12` is not an X-series baud rate (9600, 57600"),
            "{bad}"
        );
        assert!("fast".parse::<Bauds>().is_err());
        assert_eq!(Bauds::List(vec![57_600]).one("status"), Ok(57_600));
        assert!(Bauds::All
            .one("status")
            .is_err_and(|e| e.contains("`status` takes one")));
    }
}
