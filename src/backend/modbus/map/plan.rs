//! The read planning: one read request per word table over every sensor register, at most
//! [`super::MAX_READ_REGISTERS`] registers long.

use super::check::Checker;
use super::{ChannelMap, MapError, Register, Table, MAX_READ_REGISTERS};

/// One read request covering several channels of a word table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReadBlock {
    /// Table.
    pub table: Table,
    /// First register.
    pub start: u16,
    /// Registers.
    pub count: u16,
}

impl ChannelMap {
    /// Every sensor register (positions, pressures, heartbeat).
    pub fn sensor_registers(&self) -> Vec<Register> {
        let mut v: Vec<Register> = self.positions.iter().map(|p| p.channel.register).collect();
        for pair in self.pressures.iter().flatten() {
            v.push(pair.cap.register);
            v.push(pair.rod.register);
        }
        v.extend(self.heartbeat);
        v
    }

    /// The sensor reads, one block per word table (the span of its sensor registers).
    pub(super) fn plan_reads(&self, c: &Checker) -> Result<Vec<ReadBlock>, MapError> {
        let mut blocks = Vec::new();
        for table in [Table::Input, Table::Holding] {
            let regs: Vec<Register> = self
                .sensor_registers()
                .into_iter()
                .filter(|r| r.table == table)
                .collect();
            let Some(start) = regs.iter().map(|r| r.address).min() else {
                continue;
            };
            let end = regs
                .iter()
                .map(|r| u32::from(r.address) + u32::from(r.value_type.width()))
                .max()
                .unwrap_or(u32::from(start));
            let count = (end - u32::from(start)) as u16;
            if count > MAX_READ_REGISTERS {
                return Err(c.fail(
                    "position",
                    format!(
                        "the sensor channels in the {table:?} table span {count} registers \
                         ({start}..{end}); one read takes at most {MAX_READ_REGISTERS}"
                    ),
                ));
            }
            blocks.push(ReadBlock {
                table,
                start,
                count,
            });
        }
        Ok(blocks)
    }
}
