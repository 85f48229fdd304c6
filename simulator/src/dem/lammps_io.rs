//! Reading and writing LAMMPS data files (`atom_style bpm/sphere`), so that
//! this engine and the LAMMPS peer run the identical structure.
//!
//! Atoms lines are `id mol type diameter density x y z [ix iy iz]` (SI);
//! Bonds lines are `id type atom1 atom2`. Files ending in `.gz` are read
//! through `flate2`. Atoms are stored in order of increasing id.

use std::io::{BufRead, Read, Write};
use std::path::Path;

use super::error::DemError;
use super::vec3::V3;

/// A structure read from a data file.
#[derive(Debug, Clone, PartialEq)]
pub struct LammpsStructure {
    /// Centres (m).
    pub pos: Vec<V3>,
    /// Radii (m).
    pub radius: Vec<f64>,
    /// Densities (kg/m^3).
    pub density: Vec<f64>,
    /// Bonds as 0-based sphere indices.
    pub bonds: Vec<(u32, u32)>,
}

/// Reads a data file (plain or `.gz`).
pub fn read(path: &Path) -> Result<LammpsStructure, DemError> {
    let f = std::fs::File::open(path).map_err(|e| DemError::io(path, e))?;
    let mut text = String::new();
    let res = if path.extension().is_some_and(|e| e == "gz") {
        flate2::read::GzDecoder::new(f).read_to_string(&mut text)
    } else {
        std::io::BufReader::new(f).read_to_string(&mut text)
    };
    res.map_err(|e| DemError::io(path, e))?;
    parse(&text, path)
}

/// Parses the text of a data file (`path` only names it in errors).
pub fn parse(text: &str, path: &Path) -> Result<LammpsStructure, DemError> {
    let err = |line: usize, msg: String| DemError::DataFile {
        path: path.to_path_buf(),
        line,
        msg,
    };
    let mut raw = read_sections(text, &err)?;
    raw.check_counts(&err)?;
    check_atoms(&mut raw.atoms, &err)?;
    let ids: Vec<u64> = raw.atoms.iter().map(|a| a.id).collect();
    let bonds = resolve_bonds(&ids, raw.bonds, &err)?;
    let atoms = raw.atoms;
    Ok(LammpsStructure {
        pos: atoms.iter().map(|a| a.pos).collect(),
        radius: atoms.iter().map(|a| a.radius).collect(),
        density: atoms.iter().map(|a| a.density).collect(),
        bonds,
    })
}

/// An Atoms line as read, with the line it came from.
struct RawAtom {
    id: u64,
    radius: f64,
    density: f64,
    pos: V3,
    line: usize,
}

/// What [`read_sections`] collects: the atoms, the bonds as (atom id,
/// atom id, line), and the header's counts with their lines.
struct RawData {
    atoms: Vec<RawAtom>,
    bonds: Vec<(u64, u64, usize)>,
    n_atoms: Option<(usize, usize)>,
    n_bonds: Option<(usize, usize)>,
}

/// Reads the header counts and the Atoms and Bonds sections line by line,
/// checking each line on its own.
fn read_sections(
    text: &str,
    err: &impl Fn(usize, String) -> DemError,
) -> Result<RawData, DemError> {
    let mut section = String::new();
    let mut raw = RawData {
        atoms: Vec::new(),
        bonds: Vec::new(),
        n_atoms: None,
        n_bonds: None,
    };
    for (ln, line) in text.lines().enumerate() {
        let ln = ln + 1;
        if ln == 1 {
            continue; // title line
        }
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let first = line.split_whitespace().next().unwrap_or("");
        if first
            .chars()
            .next()
            .is_some_and(|c| c.is_ascii_alphabetic())
        {
            section = first.to_string();
            continue;
        }
        let t: Vec<&str> = line.split_whitespace().collect();
        match section.as_str() {
            "" => {
                if t.len() >= 2 && t[1] == "atoms" {
                    raw.n_atoms = Some((int(t[0], ln, err)? as usize, ln));
                } else if t.len() >= 2 && t[1] == "bonds" {
                    raw.n_bonds = Some((int(t[0], ln, err)? as usize, ln));
                }
            }
            "Atoms" => raw.atoms.push(atom_line(&t, ln, err)?),
            "Bonds" => {
                if t.len() < 4 {
                    return Err(err(
                        ln,
                        "a Bonds line needs 4 columns (id type atom1 atom2)".into(),
                    ));
                }
                let (a, b) = (int(t[2], ln, err)?, int(t[3], ln, err)?);
                if a == b {
                    return Err(err(ln, format!("bond from atom {a} to itself")));
                }
                raw.bonds.push((a, b, ln));
            }
            _ => {}
        }
    }
    Ok(raw)
}

/// A number of line `ln`.
fn num(s: &str, ln: usize, err: &impl Fn(usize, String) -> DemError) -> Result<f64, DemError> {
    s.parse::<f64>()
        .map_err(|_| err(ln, format!("`{s}` is not a number")))
}

/// A positive integer of line `ln`.
fn int(s: &str, ln: usize, err: &impl Fn(usize, String) -> DemError) -> Result<u64, DemError> {
    s.parse::<u64>()
        .map_err(|_| err(ln, format!("`{s}` is not a positive integer")))
}

/// One Atoms line, split into its columns `t`.
fn atom_line(
    t: &[&str],
    ln: usize,
    err: &impl Fn(usize, String) -> DemError,
) -> Result<RawAtom, DemError> {
    if t.len() < 8 {
        return Err(err(
            ln,
            format!(
                "an Atoms line needs 8 columns (id mol type diameter density x y z), found {}",
                t.len()
            ),
        ));
    }
    let d = num(t[3], ln, err)?;
    let rho = num(t[4], ln, err)?;
    if !(d > 0.0 && d.is_finite()) {
        return Err(err(ln, format!("diameter {d} must be > 0")));
    }
    if !(rho > 0.0 && rho.is_finite()) {
        return Err(err(ln, format!("density {rho} must be > 0")));
    }
    Ok(RawAtom {
        id: int(t[0], ln, err)?,
        radius: 0.5 * d,
        density: rho,
        pos: [
            num(t[5], ln, err)?,
            num(t[6], ln, err)?,
            num(t[7], ln, err)?,
        ],
        line: ln,
    })
}

impl RawData {
    /// The sections hold as many atoms and bonds as the header says, and
    /// at least one atom.
    fn check_counts(&self, err: &impl Fn(usize, String) -> DemError) -> Result<(), DemError> {
        if let Some((n, hl)) = self.n_atoms {
            if n != self.atoms.len() {
                return Err(err(
                    hl,
                    format!(
                        "header says {n} atoms, Atoms section has {}",
                        self.atoms.len()
                    ),
                ));
            }
        }
        if let Some((n, hl)) = self.n_bonds {
            if n != self.bonds.len() {
                return Err(err(
                    hl,
                    format!(
                        "header says {n} bonds, Bonds section has {}",
                        self.bonds.len()
                    ),
                ));
            }
        }
        if self.atoms.is_empty() {
            return Err(err(0, "no atoms (no Atoms section with data lines)".into()));
        }
        Ok(())
    }
}

/// Sorts the atoms by id and refuses an id used twice and two atoms at one
/// point (they have no contact normal: the run would go NaN).
fn check_atoms(
    atoms: &mut [RawAtom],
    err: &impl Fn(usize, String) -> DemError,
) -> Result<(), DemError> {
    atoms.sort_by_key(|a| (a.id, a.line));
    if let Some(w) = atoms.windows(2).find(|w| w[0].id == w[1].id) {
        return Err(err(
            w[1].line,
            format!("atom id {} already used on line {}", w[1].id, w[0].line),
        ));
    }
    let mut by_pos: Vec<usize> = (0..atoms.len()).collect();
    by_pos.sort_by(|&a, &b| {
        let (p, q) = (atoms[a].pos, atoms[b].pos);
        p[0].total_cmp(&q[0])
            .then(p[1].total_cmp(&q[1]))
            .then(p[2].total_cmp(&q[2]))
    });
    if let Some(w) = by_pos
        .windows(2)
        .find(|w| atoms[w[0]].pos == atoms[w[1]].pos)
    {
        let (a, b) = (&atoms[w[0]], &atoms[w[1]]);
        let (first, second) = if a.line < b.line { (a, b) } else { (b, a) };
        return Err(err(
            second.line,
            format!(
                "atom {} sits at the same point as atom {} (line {})",
                second.id, first.id, first.line
            ),
        ));
    }
    Ok(())
}

/// The bonds as sorted pairs of 0-based indices into `ids` (the atom ids in
/// increasing order); refuses a bond to a missing atom and a bond listed
/// twice.
fn resolve_bonds(
    ids: &[u64],
    bonds_raw: Vec<(u64, u64, usize)>,
    err: &impl Fn(usize, String) -> DemError,
) -> Result<Vec<(u32, u32)>, DemError> {
    let index = |id: u64, ln: usize| -> Result<u32, DemError> {
        ids.binary_search(&id).map(|k| k as u32).map_err(|_| {
            err(
                ln,
                format!("the bond names atom {id}, which does not exist"),
            )
        })
    };
    let mut lined = Vec::with_capacity(bonds_raw.len());
    for (a, b, ln) in bonds_raw {
        let (i, j) = (index(a, ln)?, index(b, ln)?);
        lined.push((i.min(j), i.max(j), ln));
    }
    lined.sort_unstable();
    if let Some(w) = lined
        .windows(2)
        .find(|w| (w[0].0, w[0].1) == (w[1].0, w[1].1))
    {
        return Err(err(
            w[1].2,
            format!(
                "the bond between atoms {} and {} is already listed on line {}",
                ids[w[1].0 as usize], ids[w[1].1 as usize], w[0].2
            ),
        ));
    }
    Ok(lined.into_iter().map(|(i, j, _)| (i, j)).collect())
}

/// Writes a data file readable by LAMMPS (`read_data`) and by [`read`].
pub fn write(path: &Path, s: &LammpsStructure) -> Result<(), DemError> {
    let f = std::fs::File::create(path).map_err(|e| DemError::io(path, e))?;
    let mut w = std::io::BufWriter::new(f);
    let mut go = || -> std::io::Result<()> {
        writeln!(
            w,
            "LAMMPS data file written by fertibond (atom_style bpm/sphere, units si)\n"
        )?;
        writeln!(
            w,
            "{} atoms\n1 atom types\n{} bonds\n1 bond types\n",
            s.pos.len(),
            s.bonds.len()
        )?;
        writeln!(
            w,
            "-0.01 0.02 xlo xhi\n-0.015 0.015 ylo yhi\n-0.015 0.015 zlo zhi\n"
        )?;
        writeln!(w, "Atoms # bpm/sphere\n")?;
        for k in 0..s.pos.len() {
            let p = s.pos[k];
            writeln!(
                w,
                "{} 0 1 {:e} {:e} {:e} {:e} {:e} 0 0 0",
                k + 1,
                2.0 * s.radius[k],
                s.density[k],
                p[0],
                p[1],
                p[2]
            )?;
        }
        writeln!(w, "\nBonds\n")?;
        for (n, (i, j)) in s.bonds.iter().enumerate() {
            writeln!(w, "{} 1 {} {}", n + 1, i + 1, j + 1)?;
        }
        w.flush()
    };
    go().map_err(|e| DemError::io(path, e))
}

#[allow(dead_code)]
fn _assert_bufread<R: BufRead>(_: R) {}

#[cfg(test)]
mod tests {
    use super::parse;
    use std::path::Path;

    /// A two-atom data file with `atoms` lines and `bonds` lines.
    fn file(atoms: &[&str], bonds: &[&str]) -> String {
        format!(
            "title\n\n{} atoms\n{} bonds\n\nAtoms # bpm/sphere\n\n{}\n\nBonds\n\n{}\n",
            atoms.len(),
            bonds.len(),
            atoms.join("\n"),
            bonds.join("\n")
        )
    }

    #[test]
    fn bad_structures_are_named_at_their_line() {
        let a1 = "1 0 1 1e-3 1000 0 0 0";
        let a2 = "2 0 1 1e-3 1000 1e-3 0 0";
        let p = Path::new("s.data");
        let err =
            |atoms: &[&str], bonds: &[&str]| parse(&file(atoms, bonds), p).unwrap_err().to_string();
        assert!(parse(&file(&[a1, a2], &["1 1 1 2"]), p).is_ok());
        // atoms on lines 8-9, the bond on line 13
        let e = err(&[a1, a1], &["1 1 1 2"]);
        assert!(
            e.contains("line 9") && e.contains("atom id 1 already used on line 8"),
            "{e}"
        );
        let e = err(&[a1, a2], &["1 1 2 2"]);
        assert!(e.contains("line 13") && e.contains("to itself"), "{e}");
        let e = err(&[a1, a2], &["1 1 1 2", "2 1 2 1"]);
        assert!(
            e.contains("line 14") && e.contains("already listed on line 13"),
            "{e}"
        );
        let e = err(&[a1, a2], &["1 1 1 7"]);
        assert!(e.contains("line 13") && e.contains("atom 7"), "{e}");
        let e = err(&[a1, "2 0 1 1e-3 1000 0 0 0"], &["1 1 1 2"]);
        assert!(
            e.contains("line 9") && e.contains("same point as atom 1 (line 8)"),
            "{e}"
        );
        let e = parse("title\n\nnot a data file\n", p)
            .unwrap_err()
            .to_string();
        assert!(!e.contains("line 0") && e.contains("no atoms"), "{e}");
    }
}
