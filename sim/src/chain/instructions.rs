//! What the chain does with each instruction packet: the servos it
//! addresses act on it (each reading or writing its table), and the
//! replies they owe, in the order the protocol has them answer.

use super::{Chain, Pending, FAST_SYNC_READ_FIRMWARE};
use crate::protocol::{encode_fast_status, errors, Instruction, Received, ResetKind, BROADCAST_ID};
use crate::servo::WriteEffects;
use crate::table::Family;

impl Chain {
    /// Carries out a packet; returns the replies due, in bus order.
    pub(super) fn execute(&mut self, p: &Received, line_baud: u32) -> Vec<Pending> {
        let unicast = p.id != BROADCAST_ID;
        let mut out = Vec::new();
        match &p.instruction {
            Instruction::Ping => {
                for slot in self.addressed(p.id, line_baud) {
                    let s = &self.servos[slot];
                    // Feetech's ping reply carries nothing: the model is
                    // read from the table.
                    let params = match self.family {
                        Family::Dynamixel => {
                            let mut params = s.model().number.to_le_bytes().to_vec();
                            params.push(s.firmware());
                            params
                        }
                        Family::Feetech => Vec::new(),
                    };
                    out.push(self.status(slot, 0, params));
                }
            }
            Instruction::Read { address, length } if unicast => {
                for slot in self.addressed(p.id, line_baud) {
                    out.extend(self.read_reply(slot, *address, *length));
                }
            }
            Instruction::Write { .. }
            | Instruction::RegWrite { .. }
            | Instruction::Action
            | Instruction::Reboot
            | Instruction::FactoryReset(_)
            | Instruction::Clear(_) => self.write_like(p, line_baud, &mut out),
            Instruction::SyncRead { .. }
            | Instruction::FastSyncRead { .. }
            | Instruction::SyncWrite { .. }
            | Instruction::BulkRead { .. }
            | Instruction::BulkWrite { .. }
                if !unicast =>
            {
                self.multi_servo(p, line_baud, &mut out)
            }
            // A read addressed to everyone, or a sync/bulk packet addressed
            // to one servo: real servos stay silent.
            Instruction::Read { .. }
            | Instruction::SyncRead { .. }
            | Instruction::FastSyncRead { .. }
            | Instruction::SyncWrite { .. }
            | Instruction::BulkRead { .. }
            | Instruction::BulkWrite { .. } => {}
            Instruction::Invalid { .. } => {
                if unicast && self.family == Family::Dynamixel {
                    for slot in self.addressed(p.id, line_baud) {
                        out.push(self.status(slot, errors::INSTRUCTION, Vec::new()));
                    }
                }
            }
        }
        out
    }

    /// A write-like instruction (Write, Reg Write, Action, Reboot, Factory
    /// Reset, Clear): the servos addressed act on it, their shadows too
    /// where it concerns them, and each owes the reply its Status Return
    /// Level asks for.
    fn write_like(&mut self, p: &Received, line_baud: u32, out: &mut Vec<Pending>) {
        let unicast = p.id != BROADCAST_ID;
        match &p.instruction {
            Instruction::Write { address, data } => {
                self.shadow_write(p.id, line_baud, *address, data);
                for slot in self.addressed(p.id, line_baud) {
                    let level = self.servos[slot].status_return_level();
                    let r = self.servos[slot].write(*address, data);
                    self.reply_to_write(out, slot, unicast, level, r.map(|_: WriteEffects| ()));
                }
            }
            Instruction::RegWrite { address, data } => {
                for slot in self.shadows_of(p.id, line_baud) {
                    if self.servos[slot].in_ram(*address, data.len()) {
                        let _ = self.servos[slot].reg_write(*address, data);
                    }
                }
                for slot in self.addressed(p.id, line_baud) {
                    let level = self.servos[slot].status_return_level();
                    let r = self.servos[slot].reg_write(*address, data);
                    self.reply_to_write(out, slot, unicast, level, r);
                }
            }
            Instruction::Action => {
                for slot in self.shadows_of(p.id, line_baud) {
                    let _ = self.servos[slot].action();
                }
                for slot in self.addressed(p.id, line_baud) {
                    let level = self.servos[slot].status_return_level();
                    let r = self.servos[slot].action();
                    self.reply_to_write(out, slot, unicast, level, r.map(|_| ()));
                }
            }
            Instruction::Reboot => {
                for slot in self.shadows_of(p.id, line_baud) {
                    self.servos[slot].reboot();
                }
                for slot in self.addressed(p.id, line_baud) {
                    let level = self.servos[slot].status_return_level();
                    self.reply_to_write(out, slot, unicast, level, Ok(()));
                    self.servos[slot].reboot();
                }
            }
            // A broadcast reset of everything (ids included) is refused, as
            // the e-Manual says: it would leave every servo at id 1 (the
            // catch-all below).
            Instruction::FactoryReset(kind) if unicast || *kind != ResetKind::All => {
                for slot in self.addressed(p.id, line_baud) {
                    let level = self.servos[slot].status_return_level();
                    self.reply_to_write(out, slot, unicast, level, Ok(()));
                    self.servos[slot].factory_reset(*kind);
                }
            }
            Instruction::Clear(_) => {
                for slot in self.addressed(p.id, line_baud) {
                    let level = self.servos[slot].status_return_level();
                    self.reply_to_write(out, slot, unicast, level, Ok(()));
                }
            }
            _ => {}
        }
    }

    /// A multi-servo instruction sent to all (Sync and Fast Sync Read,
    /// Sync Write, Bulk Read and Write): each id listed that listens at
    /// this baud acts, the reads' replies in the listed order.
    fn multi_servo(&mut self, p: &Received, line_baud: u32, out: &mut Vec<Pending>) {
        match &p.instruction {
            Instruction::SyncRead {
                address,
                length,
                ids,
            } => {
                let listening = self.listening(line_baud);
                for id in ids {
                    if let Some(&slot) = self.with_id(&listening, *id).first() {
                        out.extend(self.read_reply(slot, *address, *length));
                    }
                }
            }
            Instruction::FastSyncRead {
                address,
                length,
                ids,
            } => {
                out.extend(self.fast_sync_read(line_baud, *address, *length, ids));
            }
            Instruction::SyncWrite {
                address, writes, ..
            } => {
                let listening = self.listening(line_baud);
                for (id, data) in writes {
                    for slot in self.with_id(&listening, *id) {
                        let _ = self.servos[slot].write(*address, data);
                    }
                    self.shadow_write(*id, line_baud, *address, data);
                }
            }
            Instruction::BulkRead { reads } => {
                let listening = self.listening(line_baud);
                for (id, address, length) in reads {
                    if let Some(&slot) = self.with_id(&listening, *id).first() {
                        out.extend(self.read_reply(slot, *address, *length));
                    }
                }
            }
            Instruction::BulkWrite { writes } => {
                let listening = self.listening(line_baud);
                for (id, address, data) in writes {
                    for slot in self.with_id(&listening, *id) {
                        let _ = self.servos[slot].write(*address, data);
                    }
                    self.shadow_write(*id, line_baud, *address, data);
                }
            }
            _ => {}
        }
    }

    /// Queues the reply to a write-like instruction, if the Status Return
    /// Level in force when it arrived (`level`) asks for one.
    pub(super) fn reply_to_write(
        &self,
        out: &mut Vec<Pending>,
        slot: usize,
        unicast: bool,
        level: u8,
        result: Result<(), u8>,
    ) {
        if unicast && level >= 2 {
            out.push(self.status(slot, result.err().unwrap_or(0), Vec::new()));
        }
    }

    /// A Fast Sync Read's reply: the servos asked answer in order, each
    /// appending its part, until one is missing, deaf to the instruction (a
    /// firmware before v45) or drops its reply — the packet ends there,
    /// truncated, as on a real bus.
    pub(super) fn fast_sync_read(
        &mut self,
        line_baud: u32,
        address: u16,
        length: u16,
        ids: &[u8],
    ) -> Option<Pending> {
        let listening = self.listening(line_baud);
        let mut answered = Vec::with_capacity(ids.len());
        let mut corrupt_at = None;
        let mut first = None;
        for &id in ids {
            let Some(&slot) = self.with_id(&listening, id).first() else {
                break;
            };
            let servo = &mut self.servos[slot];
            if servo.firmware() < FAST_SYNC_READ_FIRMWARE || servo.status_return_level() < 1 {
                break;
            }
            let faults = &mut servo.reply_faults;
            if faults.drop > 0 {
                faults.drop -= 1;
                break;
            }
            if faults.corrupt > 0 {
                faults.corrupt -= 1;
                corrupt_at.get_or_insert(answered.len());
            }
            let (error, data) = match servo.read(address, length) {
                Ok(data) => (0, data),
                Err(e) => (e, vec![0; usize::from(length)]),
            };
            first.get_or_insert(slot);
            answered.push((id, error | servo.alert(), data));
        }
        let slot = first?;
        let mut bytes = encode_fast_status(&answered, ids.len(), length);
        if let Some(k) = corrupt_at {
            // That servo's CRC: 8 header bytes, then k+1 blocks.
            let end = 8 + (k + 1) * (usize::from(length) + 4);
            bytes[end - 1] ^= 0xA5;
        }
        Some(Pending::Fast { slot, bytes })
    }

    pub(super) fn status(&self, slot: usize, error: u8, params: Vec<u8>) -> Pending {
        Pending::Status {
            slot,
            error: error | self.servos[slot].alert(),
            params,
        }
    }

    /// Reads for a Read, Sync Read or Bulk Read; the reply, if Status Return
    /// Level allows one (1 or 2: reads are answered).
    pub(super) fn read_reply(&mut self, slot: usize, address: u16, length: u16) -> Option<Pending> {
        let r = self.servos[slot].read(address, length);
        (self.servos[slot].status_return_level() >= 1).then(|| match r {
            Ok(data) => self.status(slot, 0, data),
            Err(e) => self.status(slot, e, Vec::new()),
        })
    }

    /// A write to `id` carried out by its shadows: the RAM area only (the
    /// EEPROM cannot be changed through a Secondary ID).
    pub(super) fn shadow_write(&mut self, id: u8, line_baud: u32, address: u16, data: &[u8]) {
        for slot in self.shadows_of(id, line_baud) {
            if self.servos[slot].in_ram(address, data.len()) {
                let _ = self.servos[slot].write(address, data);
            }
        }
    }
}
