//! The versioned binary encoding of a program.
//!
//! Layout (all integers little-endian):
//!
//! | bytes | content |
//! |-------|---------|
//! | 4 | magic `GPVM` |
//! | 2 | version (`1` or `2`) |
//! | 4 | instruction count `n` |
//! | 4 | constant count `m` |
//! | 3n or 5n | instructions: opcode byte, the `u16` operand, and in version 2 the `u16` weight index |
//! | 8m | constants, `f64` |
//!
//! Version 2 added the weighted leaf (opcode 16) and its weight index. A
//! program is written in the oldest version that holds it, so programs
//! without weighted leaves keep the bytes they always had; both versions are
//! read. Decoding checks the declared sizes against the input before allocating, so
//! hostile bytes can never make it allocate more than the input's own length.

use crate::error::ProgramError;
use crate::op::Op;
use crate::program::{Instr, Program};
use crate::validate::{MAX_CONSTANTS, MAX_LENGTH, ValidProgram};

pub const MAGIC: [u8; 4] = *b"GPVM";
/// The newest version this build writes and reads.
pub const VERSION: u16 = 2;
const HEADER_LEN: usize = 14;
const CONST_LEN: usize = 8;

/// Bytes per instruction in an encoding version (1 or 2).
fn instr_len(version: u16) -> usize {
    if version == 1 { 3 } else { 5 }
}

impl Program {
    /// The binary encoding of this program.
    pub fn encode(&self) -> Vec<u8> {
        let version = if self.code.iter().any(|i| i.op == Op::Weighted) {
            2
        } else {
            1
        };
        let mut out = Vec::with_capacity(
            HEADER_LEN + instr_len(version) * self.code.len() + CONST_LEN * self.constants.len(),
        );
        out.extend_from_slice(&MAGIC);
        out.extend_from_slice(&version.to_le_bytes());
        out.extend_from_slice(&(self.code.len() as u32).to_le_bytes());
        out.extend_from_slice(&(self.constants.len() as u32).to_le_bytes());
        for instr in &self.code {
            out.push(instr.op.code());
            out.extend_from_slice(&instr.arg.to_le_bytes());
            if version >= 2 {
                out.extend_from_slice(&instr.weight.to_le_bytes());
            }
        }
        for c in &self.constants {
            out.extend_from_slice(&c.to_le_bytes());
        }
        out
    }

    /// Read the encoding back; checks the format (not the stack discipline:
    /// see [`ValidProgram::decode`]).
    pub fn decode(bytes: &[u8]) -> Result<Program, ProgramError> {
        let header = take(bytes, 0, HEADER_LEN, "the header")?;
        if header[0..4] != MAGIC {
            return Err(ProgramError::BadMagic);
        }
        let version = u16::from_le_bytes([header[4], header[5]]);
        if !(1..=VERSION).contains(&version) {
            return Err(ProgramError::BadVersion {
                found: version,
                supported: VERSION,
            });
        }
        let n_code = u32::from_le_bytes(header[6..10].try_into().expect("4 bytes")) as usize;
        let n_const = u32::from_le_bytes(header[10..14].try_into().expect("4 bytes")) as usize;
        if n_code > MAX_LENGTH {
            return Err(ProgramError::TooLong {
                length: n_code,
                limit: MAX_LENGTH,
            });
        }
        if n_const > MAX_CONSTANTS {
            return Err(ProgramError::TooManyConstants {
                length: n_const,
                limit: MAX_CONSTANTS,
            });
        }
        let instr_len = instr_len(version);
        let code_bytes = take(bytes, HEADER_LEN, n_code * instr_len, "the instructions")?;
        let const_offset = HEADER_LEN + code_bytes.len();
        let const_bytes = take(
            bytes,
            const_offset,
            n_const * CONST_LEN,
            "the constant pool",
        )?;
        let end = const_offset + const_bytes.len();
        if bytes.len() > end {
            return Err(ProgramError::TrailingBytes {
                offset: end,
                extra: bytes.len() - end,
            });
        }

        let mut code = Vec::with_capacity(n_code);
        for (position, chunk) in code_bytes.chunks_exact(instr_len).enumerate() {
            let op = Op::from_code(chunk[0])
                .filter(|&op| version >= 2 || op != Op::Weighted)
                .ok_or(ProgramError::UnknownOpcode {
                    position,
                    code: chunk[0],
                })?;
            let weight = if version >= 2 {
                u16::from_le_bytes([chunk[3], chunk[4]])
            } else {
                0
            };
            code.push(Instr {
                op,
                arg: u16::from_le_bytes([chunk[1], chunk[2]]),
                weight,
            });
        }
        let constants = const_bytes
            .chunks_exact(CONST_LEN)
            .map(|chunk| f64::from_le_bytes(chunk.try_into().expect("8 bytes")))
            .collect();
        Ok(Program { code, constants })
    }
}

impl ValidProgram {
    /// Decode untrusted bytes and validate them for `num_vars` variables.
    pub fn decode(bytes: &[u8], num_vars: usize) -> Result<ValidProgram, ProgramError> {
        ValidProgram::new(Program::decode(bytes)?, num_vars)
    }

    /// The binary encoding.
    pub fn encode(&self) -> Vec<u8> {
        self.program().encode()
    }
}

fn take<'a>(
    bytes: &'a [u8],
    offset: usize,
    needed: usize,
    what: &'static str,
) -> Result<&'a [u8], ProgramError> {
    bytes
        .get(offset..offset + needed)
        .ok_or(ProgramError::Truncated {
            what,
            offset,
            needed,
            available: bytes.len().saturating_sub(offset),
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Program {
        Program::new(
            vec![
                Instr::var(1),
                Instr::constant(0),
                Instr::function(Op::Aq),
                Instr::function(Op::Exp),
            ],
            vec![-0.125],
        )
    }

    fn weighted_sample() -> Program {
        Program::new(
            vec![
                Instr::weighted(1, 0),
                Instr::constant(1),
                Instr::function(Op::Add),
            ],
            vec![2.5, -1.0],
        )
    }

    #[test]
    fn round_trips() {
        let p = sample();
        let bytes = p.encode();
        assert_eq!(bytes.len(), HEADER_LEN + 4 * 3 + CONST_LEN);
        assert_eq!(
            bytes[4..6],
            1u16.to_le_bytes(),
            "no weighted leaf: version 1"
        );
        assert_eq!(Program::decode(&bytes).unwrap(), p);
        assert!(ValidProgram::decode(&bytes, 2).is_ok());

        let w = weighted_sample();
        let bytes = w.encode();
        assert_eq!(bytes.len(), HEADER_LEN + 3 * 5 + 2 * CONST_LEN);
        assert_eq!(bytes[4..6], 2u16.to_le_bytes());
        assert_eq!(Program::decode(&bytes).unwrap(), w);
        assert!(ValidProgram::decode(&bytes, 2).is_ok());
    }

    #[test]
    fn version_1_has_no_weighted_leaf_and_other_ops_no_weight() {
        // Opcode 16 did not exist in version 1.
        let mut v1 = sample().encode();
        v1[HEADER_LEN] = Op::Weighted.code();
        assert_eq!(
            Program::decode(&v1),
            Err(ProgramError::UnknownOpcode {
                position: 0,
                code: 16
            })
        );
        // A weight index on anything but a weighted leaf is rejected by validation.
        let mut bytes = weighted_sample().encode();
        bytes[HEADER_LEN + 5 + 3] = 1;
        assert_eq!(
            ValidProgram::decode(&bytes, 2).unwrap_err(),
            ProgramError::UnexpectedWeight {
                position: 1,
                op: Op::Const,
                weight: 1
            }
        );
    }

    #[test]
    fn rejects_damaged_bytes_with_the_cause() {
        let bytes = sample().encode();
        assert_eq!(
            Program::decode(b"NOPE00000000000000"),
            Err(ProgramError::BadMagic)
        );
        let mut wrong_version = bytes.clone();
        wrong_version[4] = 9;
        assert_eq!(
            Program::decode(&wrong_version),
            Err(ProgramError::BadVersion {
                found: 9,
                supported: 2
            })
        );
        for cut in 0..bytes.len() {
            assert!(
                matches!(
                    Program::decode(&bytes[..cut]),
                    Err(ProgramError::Truncated { .. })
                ),
                "cut {cut}"
            );
        }
        let mut longer = bytes.clone();
        longer.push(0);
        assert_eq!(
            Program::decode(&longer),
            Err(ProgramError::TrailingBytes {
                offset: bytes.len(),
                extra: 1
            })
        );
        let mut bad_op = bytes.clone();
        bad_op[HEADER_LEN + 3] = 200;
        assert_eq!(
            Program::decode(&bad_op),
            Err(ProgramError::UnknownOpcode {
                position: 1,
                code: 200
            })
        );
        assert!(matches!(
            ValidProgram::decode(&bytes, 1),
            Err(ProgramError::VariableOutOfRange { .. })
        ));
    }

    #[test]
    fn huge_declared_sizes_fail_before_allocating() {
        let mut bytes = MAGIC.to_vec();
        bytes.extend_from_slice(&1u16.to_le_bytes());
        bytes.extend_from_slice(&60_000u32.to_le_bytes());
        bytes.extend_from_slice(&60_000u32.to_le_bytes());
        assert!(matches!(
            Program::decode(&bytes),
            Err(ProgramError::Truncated {
                needed: 180_000,
                ..
            })
        ));
        bytes[6..10].copy_from_slice(&u32::MAX.to_le_bytes());
        assert!(matches!(
            Program::decode(&bytes),
            Err(ProgramError::TooLong { .. })
        ));
    }
}

/// Bytes as lowercase hex (how model files store encoded programs).
pub fn to_hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// The bytes of a hex string, or `None` if it is not an even run of hex digits.
pub fn from_hex(text: &str) -> Option<Vec<u8>> {
    if !text.len().is_multiple_of(2) {
        return None;
    }
    (0..text.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(text.get(i..i + 2)?, 16).ok())
        .collect()
}

/// The program a hex string encodes, checked to read at most `num_vars`
/// inputs: the one decode every saved model goes through. The error says
/// what is wrong (`not hex`, or the decoder's or validator's reason).
pub fn program_from_hex(text: &str, num_vars: usize) -> Result<Program, String> {
    let bytes = from_hex(text).ok_or("not hex")?;
    let program = Program::decode(&bytes).map_err(|e| e.to_string())?;
    program.validate(num_vars).map_err(|e| e.to_string())?;
    Ok(program)
}

#[cfg(test)]
mod hex_tests {
    use super::*;

    #[test]
    fn hex_round_trips_and_rejects_bad_text() {
        let bytes = [0u8, 1, 127, 128, 255];
        assert_eq!(from_hex(&to_hex(&bytes)).unwrap(), bytes);
        assert_eq!(from_hex("abc"), None);
        assert_eq!(from_hex("zz"), None);
    }

    #[test]
    fn hex_programs_decode_once_with_their_inputs_checked() {
        let program = crate::infix::parse("x0 * 2 + x1", &[]).unwrap();
        let hex = to_hex(&program.encode());
        assert_eq!(program_from_hex(&hex, 2).unwrap(), program);
        assert_eq!(program_from_hex("zz", 2).unwrap_err(), "not hex");
        assert!(
            program_from_hex(&hex[..6], 2)
                .unwrap_err()
                .contains("truncated")
        );
        assert!(program_from_hex(&hex, 1).is_err());
    }
}
