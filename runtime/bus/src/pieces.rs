//! Messages larger than one zenoh batch, sent in pieces and put together again.
//!
//! Between peers the bus runs zenoh's low-latency transport (a message is written to the socket
//! by the thread that sends it, with no transmit task to wake: half the round trip between two
//! nodes). That transport does not fragment: a message must fit one batch (32–64 KiB with its
//! headers), and a receiver that is sent a larger one closes the link. So a message above [`PIECE`] bytes is
//! sent as numbered pieces, each with a zenoh attachment that names its sender, its message
//! and its place ([`Tag`]); a receiver files pieces by (sender, message) and delivers the whole
//! once every piece is in. Messages up to [`PIECE`] bytes, nearly all of them, go as they are,
//! without an attachment, so other zenoh programs read them unchanged (docs/cosim.md gives the
//! format, for a client that wants the large ones too).
//!
//! A receiver bounds what it holds: at most [`MAX_PIECES`] pieces a message and [`MAX_OPEN`]
//! messages in assembly at once (the oldest is dropped beyond that, as a sender that died
//! mid-message leaves one open); pieces with a malformed tag are dropped.

use std::collections::{HashMap, VecDeque};

/// The largest message sent whole, and the size of every piece but the last (bytes). A zenoh
/// batch is at most a TCP link's MTU as zenoh computes it: the largest multiple of half the
/// socket's MSS below 65,495 bytes, so never less than 32,748 (49,152 on this machine's
/// loopback, measured), headers and key expression included.
pub const PIECE: usize = 30 * 1024;
/// The most pieces a message may have: 240 MiB.
pub const MAX_PIECES: u32 = 8192;
/// The most messages a receiver assembles at once.
pub const MAX_OPEN: usize = 32;
/// The most bytes of pieces a receiver holds at once, over all its open messages (a message of
/// [`MAX_PIECES`] fits): pieces that never complete their messages, which a sender that died
/// or an attacker leaves, cannot hold more.
pub const MAX_HELD: usize = 256 << 20;
/// The first bytes of every piece's attachment: which format this is.
pub const MAGIC: [u8; 4] = *b"ENP1";
/// The length of a piece's attachment.
pub const TAG_LEN: usize = 28;

/// Where a piece belongs: its attachment, little-endian `MAGIC, sender u64, message u64,
/// index u32, count u32`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Tag {
    /// The sending publisher, unique on the network (a hash of its session's id and its own
    /// number in that session).
    pub sender: u64,
    /// The message's number among the sender's.
    pub message: u64,
    /// This piece's place, from 0.
    pub index: u32,
    /// How many pieces the message has.
    pub count: u32,
}

impl Tag {
    /// The attachment's bytes.
    pub fn encode(&self) -> [u8; TAG_LEN] {
        let mut out = [0u8; TAG_LEN];
        out[..4].copy_from_slice(&MAGIC);
        out[4..12].copy_from_slice(&self.sender.to_le_bytes());
        out[12..20].copy_from_slice(&self.message.to_le_bytes());
        out[20..24].copy_from_slice(&self.index.to_le_bytes());
        out[24..28].copy_from_slice(&self.count.to_le_bytes());
        out
    }

    /// The tag in an attachment, if it is one of ours and well formed.
    pub fn decode(bytes: &[u8]) -> Option<Tag> {
        if bytes.len() != TAG_LEN || bytes[..4] != MAGIC {
            return None;
        }
        let u64_at = |i: usize| bytes[i..i + 8].try_into().ok().map(u64::from_le_bytes);
        let u32_at = |i: usize| bytes[i..i + 4].try_into().ok().map(u32::from_le_bytes);
        let tag = Tag {
            sender: u64_at(4)?,
            message: u64_at(12)?,
            index: u32_at(20)?,
            count: u32_at(24)?,
        };
        (tag.count >= 2 && tag.count <= MAX_PIECES && tag.index < tag.count).then_some(tag)
    }
}

/// One piece of a message and its tag.
pub type Piece<'a> = (Tag, &'a [u8]);

/// The pieces of `bytes` and their tags, or `None` when it goes whole (at most [`PIECE`]
/// bytes). A message of more than [`MAX_PIECES`] pieces is refused with its size.
pub fn split(bytes: &[u8], sender: u64, message: u64) -> Result<Option<Vec<Piece<'_>>>, usize> {
    if bytes.len() <= PIECE {
        return Ok(None);
    }
    let count = bytes.len().div_ceil(PIECE);
    let count = u32::try_from(count)
        .ok()
        .filter(|&c| c <= MAX_PIECES)
        .ok_or(bytes.len())?;
    Ok(Some(
        bytes
            .chunks(PIECE)
            .zip(0..count)
            .map(|(piece, index)| {
                let tag = Tag {
                    sender,
                    message,
                    index,
                    count,
                };
                (tag, piece)
            })
            .collect(),
    ))
}

/// One message in assembly.
struct Open {
    pieces: Vec<Option<Vec<u8>>>,
    missing: u32,
    /// Bytes of pieces held.
    held: usize,
}

/// Puts pieces together again, for one receiver.
#[derive(Default)]
pub struct Assembly {
    open: HashMap<(u64, u64), Open>,
    /// The open messages, oldest first.
    order: VecDeque<(u64, u64)>,
    /// Bytes of pieces held over all open messages.
    held: usize,
}

impl Assembly {
    /// Files a piece; the whole message once it is complete. A piece that does not fit the
    /// message filed under its tag (another count, a piece not at the end of the wrong size)
    /// is dropped with a warning, and so is a second copy of a piece.
    pub fn take(&mut self, tag: Tag, piece: &[u8]) -> Option<Vec<u8>> {
        let last = tag.index + 1 == tag.count;
        if piece.len() > PIECE || (!last && piece.len() != PIECE) || piece.is_empty() {
            tracing::warn!(?tag, len = piece.len(), "dropped a piece of the wrong size");
            return None;
        }
        let key = (tag.sender, tag.message);
        if !self.open.contains_key(&key) {
            if self.open.len() >= MAX_OPEN {
                self.drop_oldest(None);
            }
            self.open.insert(
                key,
                Open {
                    pieces: vec![None; tag.count as usize],
                    missing: tag.count,
                    held: 0,
                },
            );
            self.order.push_back(key);
        }
        while self.held + piece.len() > MAX_HELD && self.drop_oldest(Some(key)) {}
        let open = self.open.get_mut(&key)?;
        let fits = open.pieces.len() == tag.count as usize;
        let slot = match open.pieces.get_mut(tag.index as usize) {
            Some(slot) if fits && slot.is_none() => slot,
            _ => {
                tracing::warn!(?tag, "dropped a piece that does not fit its message");
                return None;
            }
        };
        *slot = Some(piece.to_vec());
        open.missing -= 1;
        open.held += piece.len();
        self.held += piece.len();
        if open.missing > 0 {
            return None;
        }
        let done = self.open.remove(&key)?;
        self.order.retain(|k| *k != key);
        self.held -= done.held;
        Some(done.pieces.into_iter().flatten().flatten().collect())
    }

    /// Drops the oldest open message but `keep`; whether there was one.
    fn drop_oldest(&mut self, keep: Option<(u64, u64)>) -> bool {
        let Some(i) = self.order.iter().position(|k| Some(*k) != keep) else {
            return false;
        };
        let Some(oldest) = self.order.remove(i) else {
            return false;
        };
        if let Some(dropped) = self.open.remove(&oldest) {
            self.held -= dropped.held;
        }
        tracing::warn!(
            sender = oldest.0,
            message = oldest.1,
            "dropped a message never completed"
        );
        true
    }

    /// Bytes of pieces held.
    pub fn held(&self) -> usize {
        self.held
    }

    /// How many messages are in assembly.
    pub fn open(&self) -> usize {
        self.open.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn small_messages_go_whole_and_large_ones_in_pieces() {
        assert!(split(&[1; PIECE], 1, 1).unwrap().is_none());
        let big = vec![2; PIECE * 2 + 1];
        let pieces = split(&big, 1, 1).unwrap().unwrap();
        assert_eq!(pieces.len(), 3);
        assert_eq!(pieces[2].1.len(), 1);
        assert!(split(&vec![0; PIECE * MAX_PIECES as usize + 1], 1, 1).is_err());
    }

    #[test]
    fn malformed_tags_are_not_ours() {
        let tag = Tag {
            sender: 7,
            message: 9,
            index: 1,
            count: 3,
        };
        assert_eq!(Tag::decode(&tag.encode()), Some(tag));
        assert_eq!(Tag::decode(&tag.encode()[..27]), None);
        let mut bad = tag.encode();
        bad[0] = b'X';
        assert_eq!(Tag::decode(&bad), None);
        for (index, count) in [(3, 3), (0, 1), (0, MAX_PIECES + 1)] {
            let t = Tag {
                index,
                count,
                ..tag
            };
            assert_eq!(Tag::decode(&t.encode()), None, "{index} of {count}");
        }
    }

    #[test]
    fn a_receiver_holds_at_most_max_open_messages() {
        let mut assembly = Assembly::default();
        for message in 0..(MAX_OPEN as u64 + 5) {
            let tag = Tag {
                sender: 1,
                message,
                index: 0,
                count: 2,
            };
            assert_eq!(assembly.take(tag, &[0; PIECE]), None);
        }
        assert_eq!(assembly.open(), MAX_OPEN);
        // The oldest were dropped: their last piece completes nothing.
        let late = Tag {
            sender: 1,
            message: 0,
            index: 1,
            count: 2,
        };
        assert_eq!(assembly.take(late, &[0; 3]), None);
    }

    #[test]
    fn a_receiver_holds_at_most_max_held_bytes() {
        let mut assembly = Assembly::default();
        // Messages of MAX_PIECES pieces, each sent but for its last piece: never complete.
        let per_message = (MAX_PIECES as usize - 1) * PIECE;
        let piece = vec![0u8; PIECE];
        for message in 0..3u64 {
            for index in 0..MAX_PIECES - 1 {
                let tag = Tag {
                    sender: 9,
                    message,
                    index,
                    count: MAX_PIECES,
                };
                assert_eq!(assembly.take(tag, &piece), None);
                assert!(assembly.held() <= MAX_HELD);
            }
        }
        // Two do not fit: only the newest is left, whole.
        assert_eq!(assembly.open(), 1);
        assert_eq!(assembly.held(), per_message);
    }

    #[test]
    fn pieces_that_do_not_fit_are_dropped() {
        let mut assembly = Assembly::default();
        let tag = |index, count| Tag {
            sender: 1,
            message: 1,
            index,
            count,
        };
        assert_eq!(assembly.take(tag(0, 3), &[1; PIECE]), None);
        // A second copy, another count, a short piece before the last.
        assert_eq!(assembly.take(tag(0, 3), &[9; PIECE]), None);
        assert_eq!(assembly.take(tag(1, 4), &[9; PIECE]), None);
        assert_eq!(assembly.take(tag(1, 3), &[9; 10]), None);
        assert_eq!(assembly.take(tag(1, 3), &[2; PIECE]), None);
        let whole = assembly.take(tag(2, 3), &[3; 5]).unwrap();
        assert_eq!(whole.len(), 2 * PIECE + 5);
        assert!(whole[..PIECE].iter().all(|&b| b == 1));
        assert_eq!(assembly.open(), 0);
    }

    proptest! {
        /// Whatever order pieces of several senders' messages arrive in, each message comes
        /// out once, whole, when its last piece is in.
        #[test]
        fn interleaved_pieces_make_their_messages(
            lens in proptest::collection::vec(PIECE + 1..4 * PIECE, 1..4),
            order in any::<u64>(),
        ) {
            let messages: Vec<Vec<u8>> = lens
                .iter()
                .enumerate()
                .map(|(m, &len)| (0..len).map(|i| (i * 31 + m) as u8).collect())
                .collect();
            let mut all: Vec<(Tag, Vec<u8>)> = messages
                .iter()
                .enumerate()
                .flat_map(|(m, bytes)| {
                    split(bytes, m as u64 % 2, m as u64)
                        .unwrap()
                        .unwrap()
                        .into_iter()
                        .map(|(t, p)| (t, p.to_vec()))
                        .collect::<Vec<_>>()
                })
                .collect();
            // A deterministic shuffle from `order`.
            let mut state = order | 1;
            for i in (1..all.len()).rev() {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                all.swap(i, (state % (i as u64 + 1)) as usize);
            }
            let mut assembly = Assembly::default();
            let mut out = Vec::new();
            for (tag, piece) in &all {
                if let Some(whole) = assembly.take(*tag, piece) {
                    out.push(whole);
                }
            }
            prop_assert_eq!(out.len(), messages.len());
            for whole in &out {
                prop_assert!(messages.contains(whole));
            }
            prop_assert_eq!(assembly.open(), 0);
            prop_assert_eq!(assembly.held(), 0);
        }
    }
}
